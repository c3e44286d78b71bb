# Writes Roby::StateSpace / Roby::StateField dumps (type 'u') with the
# payload Roby writes (a Marshal dump of [[[name, Marshal dump], ...],
# aliases]) and with payloads of other shapes, one size-prefixed Marshal dump
# each, in the order of CASES.
#
#   ruby state_payloads.rb OUT
require_relative 'state_space'

def fields(members, aliases = nil)
  Marshal.dump([members.map { |name, value| [name, Marshal.dump(value)] }, aliases])
end

good_field = Roby::StateField.new(fields([[:x, 1.5], [:y, 'two']]))
bad_field = Roby::StateField.new(Marshal.dump([[[:x, 2**40]], nil]))
CASES = {
  'as Roby writes it' => fields([[:pose, good_field], [:count, 3]], { a: :pose }),
  'a field value that is an Integer, not a dump' => Marshal.dump([[[:x, 2**40]], nil]),
  'a field value that is an Array of bytes' => Marshal.dump([[[:x, [4, 8, 48]]], nil]),
  'the payload is not Marshal' => 'not marshal',
  'the payload is cut' => fields([[:x, 1]])[0..-3],
  'the payload is a Hash' => Marshal.dump({ x: Marshal.dump(1) }),
  'three items, not two' => Marshal.dump([[], nil, nil]),
  'members not an Array' => Marshal.dump([{ x: 1 }, nil]),
  'a member of three items' => Marshal.dump([[[:x, Marshal.dump(1), 2]], nil]),
  'a name that is an Integer' => Marshal.dump([[[7, Marshal.dump(1)]], nil]),
  'a field dump that is not Marshal' => Marshal.dump([[[:x, "\x04\x08["]], nil]),
  'a sub-field whose payload is bad' => fields([[:pose, bad_field], [:count, 3]])
}.freeze

File.open(ARGV[0], 'wb') do |io|
  CASES.each_value do |payload|
    data = Marshal.dump(Roby::StateSpace.new(payload.b))
    io.write([data.size].pack('L<'))
    io.write(data)
  end
end
