# Semantic mutations of a real Roby log: every chunk is loaded with Ruby's own
# Marshal.load, one mutation changes the decoded values, and every chunk is
# dumped again with Ruby's Marshal.dump. The result is valid Marshal whose
# content a reader must not trust.
#
#   ruby mutate.rb IN OUT MUTATION [ARG ...]   one named mutation (see MUTATIONS)
#   ruby mutate.rb IN OUTDIR --random COUNT SEED [surfaces]   COUNT seeded
#       mutations, OUTDIR/NNNN.log each, their names on stdout (one line per
#       file); with surfaces, also those of timings, model names and timepoints
require_relative 'missing_constants'
require_relative 'hostile'

V5 = 'Roby::DRoby::V5::'
MARKER = 'ROBY-LOG-BRIDGE-SPLICE'.b

# Stand-ins of user-defined classes dump what they loaded.
def restore_dumpers
  ObjectSpace.each_object(Class) do |c|
    if c.singleton_methods(false).include?(:_load) && !c.method_defined?(:_dump)
      c.define_method(:_dump) { |_level| @__payload }
    end
    if c.method_defined?(:marshal_load) && !c.method_defined?(:marshal_dump)
      c.define_method(:marshal_dump) { @__data }
    end
  end
end

def read_log(path)
  data = File.binread(path)
  pos = 11
  size = data[pos, 4].unpack1('L<')
  options = MissingConstants.load(data[pos + 4, size])
  pos += 4 + size
  chunks = []
  while pos < data.size
    size = data[pos, 4].unpack1('L<')
    chunks << MissingConstants.load(data[pos + 4, size])
    pos += 4 + size
  end
  [data[0, 11], options, chunks]
end

def frame(value) = [value.bytesize].pack('L<') + value

# A chunk's dump; a trailing MARKER (last thing dumped) replaced by raw bytes.
def dump_chunk(chunk, splice)
  data = Marshal.dump(chunk)
  return data unless splice

  at = data.rindex("\"#{[MARKER.size + 5].pack('C')}#{MARKER}".b)
  data[0, at] + splice
end

def write_log(path, prologue, options, chunks, splice = {})
  restore_dumpers
  File.open(path, 'wb') do |io|
    io.write(prologue)
    io.write(frame(options.is_a?(String) ? options : Marshal.dump(options)))
    chunks.each_with_index { |c, i| io.write(frame(dump_chunk(c, splice[i]))) }
  end
end

# Every object of the decoded values, depth first, each once.
def each_object(value, seen = {}, &block)
  return if seen.key?(value.object_id)

  seen[value.object_id] = true
  yield value
  case value
  when Array then value.each { |v| each_object(v, seen, &block) }
  when Hash then value.each { |k, v| each_object(k, seen, &block); each_object(v, seen, &block) }
  else
    value.instance_variables.each { |iv| each_object(value.instance_variable_get(iv), seen, &block) }
  end
end

# [chunk index, message index] of every message (name, sec, usec, args).
def messages(chunks)
  chunks.each_with_index.flat_map do |c, ci|
    c.is_a?(Array) ? (0...(c.size / 4)).map { |mi| [ci, mi] } : []
  end
end

def first_object(chunks, suffix)
  chunks.each_with_index do |c, ci|
    each_object(c) { |o| return [ci, o] if o.class.name.to_s.end_with?(suffix) }
  end
  raise "no #{suffix} in the log"
end

def first_message(chunks, name)
  messages(chunks).each do |ci, mi|
    return [ci, mi] if chunks[ci][mi * 4] == name
  end
  raise "no #{name} in the log"
end

def args_of(chunks, ci, mi) = chunks[ci][mi * 4 + 3]

# The droby id of an emitted event's generator.
def generator_id(event)
  event.instance_variable_get(:@generator).instance_variable_get(:@droby_id)
       .instance_variable_get(:@id)
end

# The Hash that holds a loaded Set's members as keys (Set is a stand-in here).
def members(set) = set.nil? ? {} : set.instance_variable_get(:@hash)

# The first merged plan that has a mission task, and the dump of its first one.
def mission_dump(chunks)
  messages(chunks).each do |ci, mi|
    next unless chunks[ci][mi * 4] == :merged_plan

    plan = args_of(chunks, ci, mi)[1]
    first = members(plan.instance_variable_get(:@mission_tasks)).keys.first or next
    id = first.instance_variable_get(:@id)
    plan.instance_variable_get(:@tasks).each_slice(2) do |rid, dump|
      return [plan, dump] if rid.instance_variable_get(:@id) == id
    end
  end
  raise 'no mission task in a merged plan'
end

# {task event id => [task id, symbol]} of every merged plan.
def task_events(chunks)
  messages(chunks).each_with_object({}) do |(ci, mi), out|
    next unless chunks[ci][mi * 4] == :merged_plan

    pairs = args_of(chunks, ci, mi)[1].instance_variable_get(:@task_events) || []
    pairs.each_slice(2) do |rid, dump|
      out[rid.instance_variable_get(:@id)] =
        [dump.instance_variable_get(:@task).instance_variable_get(:@id),
         dump.instance_variable_get(:@symbol)]
    end
  end
end

def bomb(levels, width = 10)
  v = [1]
  levels.times { v = [v] * width }
  v
end

# A Time whose offset is an Object, written by hand (Ruby refuses to make one).
def time_with_object_offset
  payload = Marshal.dump(Time.at(1_700_000_000).utc)[4, 8]
  "Iu:\tTime\r#{payload}\x06:\voffseto:\vObject\x00".b
end

# the values the core's seeded draws pick from (their order keeps the draws)
CORE_VALUES = {
  'int' => -> { 42 }, 'string' => -> { 'x' }, 'module' => -> { String },
  'hash' => -> { { a: 1 } }, 'array' => -> { [1, 2] }, 'nil' => -> { nil },
  'float' => -> { 1.5 }, 'symbol' => -> { :sym }, 'bomb' => -> { bomb(10) },
  'huge' => -> { 10**5000 }
}.freeze
VALUES = CORE_VALUES.merge(
  'bignum' => -> { 2**1000 }, 'max_float' => -> { 1e308 }, 'min_float' => -> { -1e308 }
).freeze

# Values that only named mutations use (not drawn by --random: its seeds stay valid):
# bytes that are no UTF-8, as a String and as the name of a task argument.
NAMED_VALUES = {
  'bytes' => -> { "A\xFF\xFE\xC3".b },
  'binary_name' => -> { { "A\xFF\xFE\xC3".b.to_sym => 1, "\xC3\xA9t\xC3\xA9".b.to_sym => 2 } }
}.freeze

def value_named(name) = VALUES.fetch(name) { NAMED_VALUES.fetch(name) }.call

# name => lambda(prologue, options, chunks, *args) -> [options, chunks, splice]
MUTATIONS = {
  # IVAR VALUE: an ivar of the first object whose class ends with SUFFIX
  'set_ivar' => lambda do |_p, o, c, suffix, ivar, value|
    _, obj = first_object(c, suffix)
    obj.instance_variable_set(ivar.to_sym, value_named(value))
    [o, c]
  end,
  'extra_ivar' => lambda do |_p, o, c, suffix|
    _, obj = first_object(c, suffix)
    obj.instance_variable_set(:@added_by_a_plugin, 1)
    [o, c]
  end,
  'plan_class_id' => lambda do |_p, o, c|
    _, plan = first_object(c, 'PlanDumper::DRoby')
    plan.instance_variable_set(:@plan_class, plan.instance_variable_get(:@droby_id))
    [o, c]
  end,
  'droby_id_array' => lambda do |_p, o, c|
    _, id = first_object(c, 'V5::DRobyID')
    id.instance_variable_set(:@id, [1, 2])
    [o, c]
  end,
  'self_arguments' => lambda do |_p, o, c|
    _, task = first_object(c, 'TaskDumper::DRoby')
    args = task.instance_variable_get(:@arguments)
    args[:itself] = args
    [o, c]
  end,
  'self_args' => lambda do |_p, o, c, name|
    ci, mi = first_message(c, name.to_sym)
    args = args_of(c, ci, mi)
    args << args
    [o, c]
  end,
  'time' => lambda do |_p, o, c, index, sec, usec|
    ci, mi = messages(c)[Integer(index)]
    c[ci][mi * 4 + 1] = Integer(sec)
    c[ci][mi * 4 + 2] = Integer(usec)
    [o, c]
  end,
  'arg_value' => lambda do |_p, o, c, name, value|
    ci, mi = first_message(c, name.to_sym)
    args_of(c, ci, mi) << VALUES.fetch(value).call
    [o, c]
  end,
  'time_offset_object' => lambda do |_p, o, c|
    ci, mi = first_message(c, :cycle_end)
    raise 'cycle_end is not last' unless mi == c[ci].size / 4 - 1

    args_of(c, ci, mi) << MARKER
    [o, c, { ci => time_with_object_offset }]
  end,
  'plugins' => ->(_p, o, c, value) { [o.merge(plugins: VALUES.fetch(value).call), c] },
  'cycle_start' => lambda do |_p, o, c, value|
    ci, mi = first_message(c, :cycle_end)
    args_of(c, ci, mi)[0][:start] = VALUES.fetch(value).call
    [o, c]
  end,
  # the cycle_end timing information of cycle INDEX only: KEY (a Symbol; gc.KEY: in :gc) set to VALUE
  'cycle_info_at' => lambda do |_p, o, c, index, key, value|
    info = c[Integer(index)].each_slice(4).find { |m, *| m == :cycle_end }[3][0]
    info = info[:gc] if key.start_with?('gc.')
    info[key.delete_prefix('gc.').to_sym] = value_named(value)
    [o, c]
  end,
  # KEY of every cycle_end info set to VALUE (a Hash's key: a Symbol)
  'cycle_info' => lambda do |_p, o, c, key, value|
    messages(c).each do |ci, mi|
      args_of(c, ci, mi)[0][key.to_sym] = VALUES.fetch(value).call if c[ci][mi * 4] == :cycle_end
    end
    [o, c]
  end,
  # every task model anonymous, with no supermodel to be named after
  'anonymous_models' => lambda do |_p, o, c|
    c.each do |chunk|
      each_object(chunk) do |obj|
        next unless obj.class.name.to_s.end_with?('Models::TaskDumper::DRoby')

        obj.instance_variable_set(:@name, nil)
        obj.instance_variable_set(:@supermodel, nil)
      end
    end
    [o, c]
  end,
  # every task model dump its own supermodel (its own id as @supermodel)
  'self_supermodel' => lambda do |_p, o, c|
    c.each do |chunk|
      each_object(chunk) do |obj|
        next unless obj.class.name.to_s.end_with?('Models::TaskDumper::DRoby')

        obj.instance_variable_set(:@supermodel, obj.instance_variable_get(:@remote_siblings)[nil])
      end
    end
    [o, c]
  end,
  'cycle_not_array' => ->(_p, o, c, index) { c[Integer(index)] = { a: 1 }; [o, c] },
  'cycle_odd_length' => ->(_p, o, c, index) { c[Integer(index)].pop; [o, c] },
  'rename' => lambda do |_p, o, c, index, name|
    ci, mi = messages(c)[Integer(index)]
    c[ci][mi * 4] = name.to_sym
    [o, c]
  end,
  # every message named NAME renamed to NEW
  'rename_all' => lambda do |_p, o, c, name, new|
    messages(c).each { |ci, mi| c[ci][mi * 4] = new.to_sym if c[ci][mi * 4] == name.to_sym }
    [o, c]
  end,
  # message INDEX: its argument POS replaced (or appended) by VALUE
  'set_arg' => lambda do |_p, o, c, index, pos, value|
    ci, mi = messages(c)[Integer(index)]
    args = args_of(c, ci, mi)
    args[[Integer(pos), args.size].min] = value_named(value)
    [o, c]
  end,
  # message INDEX: the @id of its argument POS (a DRobyID, or the one of a RemoteDRobyID)
  'arg_id' => lambda do |_p, o, c, index, pos, value|
    ci, mi = messages(c)[Integer(index)]
    id = args_of(c, ci, mi)[Integer(pos)]
    id = id.instance_variable_get(:@droby_id) if id.instance_variable_defined?(:@droby_id)
    id.instance_variable_set(:@id, VALUES.fetch(value).call)
    [o, c]
  end,
  'args_not_array' => lambda do |_p, o, c, index|
    ci, mi = messages(c)[Integer(index)]
    c[ci][mi * 4 + 3] = 7
    [o, c]
  end,
  'duplicate_cycle' => ->(_p, o, c, index) { c.insert(Integer(index), c[Integer(index)]); [o, c] },
  'swap_cycles' => lambda do |_p, o, c, a, b|
    c[Integer(a)], c[Integer(b)] = c[Integer(b)], c[Integer(a)]
    [o, c]
  end,
  'bomb' => lambda do |_p, o, c, name, levels|
    ci, mi = first_message(c, name.to_sym)
    args_of(c, ci, mi) << bomb(Integer(levels))
    [o, c]
  end,
  # the first emission of a task's FIRED event preceded by one of its ADDED event
  # (same time and propagation): a task that emitted both before it stopped
  'also_fire' => lambda do |_p, o, c, fired, added|
    events = task_events(c)
    ci, mi = messages(c).find do |ci, mi|
      c[ci][mi * 4] == :generator_fired &&
        events.dig(generator_id(args_of(c, ci, mi)[0]), 1) == fired.to_sym
    end
    raise "no #{fired} emission in the log" unless ci

    copy = Marshal.load(Marshal.dump(c[ci][mi * 4, 4]))
    task = events[generator_id(copy[3][0])][0]
    target, = events.find { |_, (t, symbol)| t == task && symbol == added.to_sym }
    raise "no #{added} event on that task" unless target

    remote = copy[3][0].instance_variable_get(:@generator)
    remote.instance_variable_get(:@droby_id).instance_variable_set(:@id, target)
    c[ci][mi * 4, 0] = copy
    [o, c]
  end,
  # a mission task of a merged plan told by one of the two ways only: its dump's
  # flags (not in @mission_tasks) or @mission_tasks (its :mission flag false)
  'mission_by' => lambda do |_p, o, c, way|
    plan, task = mission_dump(c)
    if way == 'flags'
      missions = members(plan.instance_variable_get(:@mission_tasks))
      missions.delete(missions.keys.first)
    else
      task.instance_variable_get(:@flags)[:mission] = false
    end
    [o, c]
  end,
  'none' => ->(_p, o, c) { [o, c] },
  # an attacker's text in every String and shown Symbol (hostile.rb)
  'hostile' => ->(_p, o, c) { [o, Hostile.new.apply(c)] },
  'bomb_only' => lambda do |_p, o, _c, levels|
    [o, [[:cycle_end, 1_700_000_000, 0, [{ cycle_index: 0, bomb: bomb(Integer(levels)) }]]]]
  end
}.freeze

# Seeded random mutations: [name, args] drawn for a log's content.
class Mutations
  # surfaces: also the mutations the roby-log surfaces read (timings, model names,
  # timepoints); without, the draws are those the core's fuzz has always made
  def initialize(seed, surfaces: false)
    @rng = Random.new(seed)
    @surfaces = surfaces
  end

  def rand(*args) = @rng.rand(*args)

  def pick(list) = list[@rng.rand(list.size)]

  def mutation(chunks)
    count = chunks.map { |c| c.is_a?(Array) ? c.size / 4 : 0 }.sum
    idx = -> { rand([count, 1].max).to_s }
    cyc = -> { rand(chunks.size).to_s }
    value = -> { pick((@surfaces ? VALUES : CORE_VALUES).keys) }
    suffixes = %w[TaskDumper::DRoby TaskEventGeneratorDumper::DRoby PlanDumper::DRoby
                  EventDumper::DRoby V5::DRobyID RemoteDRobyID DRobyModel
                  Models::TaskDumper::DRoby ExecutionExceptionDumper::DRoby
                  LocalizedErrorDumper::DRoby BidirectionalGraphDumper::DRoby
                  ExceptionDumper::DRoby]
    ivars = %w[@tasks @mission_tasks @permanent_tasks @task_events @free_events @model
               @plan_class @vertices @original_exceptions @generator @propagation_id
               @time @context @id @droby_id @remote_siblings @arguments @flags @task
               @symbol @supermodel @provided_models @name @trace @exception @events
               @failure_point @message @exception_class @edges @peer_id @formatted_message]
    times = [['-1', '0'], [(2**31).to_s, '0'], [(2**64).to_s, '0'], [(10**400).to_s, '0'],
             ['0', (10**18).to_s], ['1700000000', '-5'], [(2**31 - 1).to_s, '999999']]
    timepoints = %w[timepoint timepoint_group_start timepoint_group_end]
    timings = %w[start end utime stime dump_time actual_start gc gc_total_time cycle_index
                 log_queue_size plan_task_count pre_oob_gc]
    case rand(@surfaces ? 20 : 16)
    when 16 then ['cycle_info', pick(timings), value.call]
    when 17 then ['anonymous_models']
    when 18 then ['rename', idx.call, pick(timepoints)]
    when 19 then ['arg_value', pick(timepoints), value.call]
    when 14, 15 then ['set_arg', idx.call, rand(5).to_s, value.call]
    when 0, 1, 2 then ['set_ivar', pick(suffixes), pick(ivars), value.call]
    when 3 then ['extra_ivar', pick(suffixes)]
    when 4 then ['time', idx.call, *pick(times)]
    when 5 then ['rename', idx.call, pick(%w[no_such_message cycle_end merged_plan garbage
                                             generator_fired task_status_change])]
    when 6 then ['args_not_array', idx.call]
    when 7 then ['cycle_start', value.call]
    when 8 then [pick(%w[cycle_not_array cycle_odd_length duplicate_cycle]), cyc.call]
    when 9 then ['swap_cycles', cyc.call, cyc.call]
    when 10 then ['bomb', pick(%w[cycle_end merged_plan generator_fired register_executable_plan]),
                  (4 + rand(7)).to_s]
    when 11 then ['plugins', value.call]
    when 12 then [pick(%w[droby_id_array plan_class_id self_arguments time_offset_object])]
    else ['arg_value', pick(%w[generator_fired merged_plan task_status_change cycle_end
                               exception_notification]), value.call]
    end
  end
end

def apply(prologue, options, chunks, name, args)
  MUTATIONS.fetch(name).call(prologue, options, chunks, *args)
end

input, output, name, *args = ARGV
if name == '--random'
  count, seed = args[0, 2].map { |a| Integer(a) }
  rng = Mutations.new(seed, surfaces: args[2] == 'surfaces')
  source = File.binread(input)
  count.times do |i|
    prologue, options, chunks = read_log(input)
    mutation = rng.mutation(chunks)
    begin
      opts, chunks, splice = apply(prologue, options, chunks, *mutation.then { |n, *a| [n, a] })
      write_log(File.join(output, format('%04d.log', i)), prologue, opts, chunks, splice || {})
      puts "#{format('%04d.log', i)} #{mutation.join(' ')}"
    rescue RuntimeError => e # the log has nothing to mutate that way: an unmutated copy
      File.binwrite(File.join(output, format('%04d.log', i)), source)
      puts "#{format('%04d.log', i)} none (#{e.message})"
    end
  end
else
  prologue, options, chunks = read_log(input)
  opts, chunks, splice = apply(prologue, options, chunks, name, args)
  write_log(output, prologue, opts, chunks, splice || {})
end
