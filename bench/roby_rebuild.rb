# Roby's own pass over a log, the work `convert` does in Roby's terms: its
# Logfile::Reader and DRoby::PlanRebuilder, cycle after cycle, as the plan
# rebuilder widget of roby-log analyzes a log (without its snapshots).
# Needs Roby and its dependencies on RUBYLIB (see bench/README.md).
# Prints JSON: {"cycles", "messages", "seconds"} (the whole loop: reading,
# Roby's decoding, rebuilding) and "plan_task_count_mismatches": the cycles
# after which the rebuilt plan does not hold as many tasks as Roby logged in
# that cycle's cycle_end (0: the rebuild is sane).
require 'json'
require 'roby'
require 'roby/droby/logfile/reader'
require 'roby/droby/plan_rebuilder'

reader = Roby::DRoby::Logfile::Reader.open(ARGV[0])   # its index is left alone
rebuilder = Roby::DRoby::PlanRebuilder.new
cycles = messages = mismatches = 0
start = Process.clock_gettime(Process::CLOCK_MONOTONIC)
while (data = reader.load_one_cycle)
  rebuilder.process_one_cycle(data)
  rebuilder.clear_integrated
  cycles += 1
  messages += data.size / 4
  mismatches += 1 if rebuilder.plan.tasks.size != rebuilder.stats[:plan_task_count]
end
elapsed = Process.clock_gettime(Process::CLOCK_MONOTONIC) - start
puts JSON.generate(cycles: cycles, messages: messages, seconds: elapsed,
                   plan_task_count_mismatches: mismatches)
