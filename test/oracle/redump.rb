# Re-dumps a Roby log as another Roby release or a plugin would write it:
# every chunk is loaded with Ruby's Marshal, the objects of some classes get
# an ivar more or lose one, and the chunk is dumped again. The log's prologue
# is kept, so OUT is a Roby log too (without its index).
#
#   ruby redump.rb LOG OUT SPEC.json
#
# SPEC: {"add": {class name: ivar}, "drop": {class name: ivar}}; an added
# ivar holds a Hash naming its class.
require 'json'
require_relative 'missing_constants'

# Changes the objects of a loaded chunk in place, each once.
class Redumper
  def initialize(spec)
    @add = spec['add']
    @drop = spec['drop']
    @seen = {}
  end

  def visit(obj)
    return if @seen[obj.object_id] || obj.is_a?(Module)

    @seen[obj.object_id] = true
    children(obj).each { |child| visit(child) }
    change(obj)
  end

  def children(obj)
    case obj
    when Array then obj
    when Hash then obj.keys + obj.values
    when Struct then obj.to_a
    else obj.instance_variables.map { |name| obj.instance_variable_get(name) }
    end
  end

  def change(obj)
    keep_format(obj.class) if obj.instance_variable_defined?(:@__payload) ||
                              obj.instance_variable_defined?(:@__data)
    name = obj.class.name
    obj.instance_variable_set(@add[name], { 'plugin' => name }) if @add.key?(name)
    return unless @drop.key?(name) && obj.instance_variable_defined?(@drop[name])

    obj.remove_instance_variable(@drop[name])
  end

  # Dump what MissingConstants loaded (_load, marshal_load) as it was.
  def keep_format(klass)
    klass.define_method(:_dump) { |_level| @__payload } if klass.respond_to?(:_load)
    klass.define_method(:marshal_dump) { @__data } if klass.method_defined?(:marshal_load)
  end
end

log, out, spec = ARGV
redumper = Redumper.new(JSON.parse(File.read(spec)))
File.open(log, 'rb') do |io|
  File.open(out, 'wb') do |dest|
    dest.write(io.read(11))
    while (head = io.read(4)) && head.size == 4
      value = MissingConstants.load(io.read(head.unpack1('L<')))
      redumper.visit(value)
      data = Marshal.dump(value)
      dest.write([data.size].pack('L<'))
      dest.write(data)
    end
  end
end
