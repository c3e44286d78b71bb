# Rewrites one field of one message of a real Roby log with Ruby's Marshal:
# the log stays valid Marshal, with content of an unexpected type.
#
#   ruby retype.rb SRC DST CYCLE MESSAGE PATH VALUE
#
# In cycle CYCLE (0-based) of SRC, the first message named MESSAGE gets the
# value at PATH (dot-separated: an argument index, then array indexes or
# @ivars) replaced by the Ruby expression VALUE. That chunk is dumped again by
# Ruby; the prologue, options header and every other chunk are copied as they
# are. Prints the byte offset of the rewritten chunk's size prefix.
require_relative 'missing_constants'

src, dst, cycle_arg, message, path, value = ARGV
data = File.binread(src)
pos = 11
pos += 4 + data[pos, 4].unpack1('L<')
out = data[0, pos].b
index = 0
target = Integer(cycle_arg)
rewritten = nil
while pos < data.size
  size = data[pos, 4].unpack1('L<')
  chunk = data[pos + 4, size]
  if index == target
    cycle = MissingConstants.load(chunk)
    name_at = (0...cycle.size).step(4).find { |i| cycle[i] == message.to_sym }
    raise "no #{message} in cycle #{index}" unless name_at

    *steps, last = path.split('.')
    holder = steps.inject(cycle[name_at + 3]) do |obj, step|
      step.start_with?('@') ? obj.instance_variable_get(step) : obj[Integer(step)]
    end
    new_value = eval(value) # rubocop:disable Security/Eval
    if last.start_with?('@') then holder.instance_variable_set(last, new_value)
    else holder[Integer(last)] = new_value
    end
    chunk = Marshal.dump(cycle)
    rewritten = out.size
  end
  out << [chunk.bytesize].pack('L<') << chunk.b
  pos += 4 + size
  index += 1
end
raise "the log has no cycle #{target}" unless rewritten

File.binwrite(dst, out)
puts rewritten
