# Ruby's decode-only reference: Marshal.load of every cycle chunk of a Roby
# log, Roby's classes defined on the fly (test/oracle/missing_constants.rb).
# Prints JSON: {"messages": N, "seconds": T}.
# With --serve, it prints {"chunks": N} once the classes are defined, then
# times each range of chunks asked on its standard input ("first end" per
# line, end excluded) and answers each with that JSON: a caller can then
# alternate Ruby and its own decoder on the same chunks, moments apart.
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

def time_decode(chunks)
  start = Process.clock_gettime(Process::CLOCK_MONOTONIC)
  messages = chunks.sum { |c| MissingConstants.load(c).size / 4 }
  elapsed = Process.clock_gettime(Process::CLOCK_MONOTONIC) - start
  JSON.generate(messages: messages, seconds: elapsed)
end

if ARGV[1] == '--serve'
  $stdout.sync = true
  puts JSON.generate(chunks: chunks.size)
  $stdin.each_line do |line|
    first, last = line.split.map(&:to_i)
    puts time_decode(chunks[first...last])
  end
else
  puts time_decode(chunks)
end
