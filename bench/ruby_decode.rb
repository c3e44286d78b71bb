# Ruby's decode-only reference: Marshal.load of every cycle chunk of a Roby
# log, Roby's classes defined on the fly (test/oracle/missing_constants.rb).
# Prints JSON: {"messages": N, "seconds": T}.
require 'json'
require_relative '../test/oracle/missing_constants'

io = File.open(ARGV[0], 'rb')
io.read(11)
io.read(io.read(4).unpack1('L<'))
chunks = []
while (head = io.read(4)) && head.size == 4
  chunks << io.read(head.unpack1('L<'))
end
# define the missing classes first, so that only decoding is timed
chunks.each { |c| MissingConstants.load(c) }
start = Process.clock_gettime(Process::CLOCK_MONOTONIC)
messages = chunks.sum { |c| MissingConstants.load(c).size / 4 }
elapsed = Process.clock_gettime(Process::CLOCK_MONOTONIC) - start
puts JSON.generate(messages: messages, seconds: elapsed)
