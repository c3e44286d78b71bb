# Writes dumps of Roby's classes with other ivars (or Struct members) than
# the current Roby's, as other Roby releases and plugins write them: one
# size-prefixed Marshal dump per object, one of all objects in an Array (so
# later objects of a class link its name and ivar names), then the Structs.
#
#   ruby variants.rb SPEC.json OUT
#
# SPEC: {"objects": [[class name, [ivar, ...]], ...],
#        "structs": [[class name, [member, ...]], ...]}
# Each ivar or member gets a value of its own; exception classes also get a
# message and a backtrace, as Roby's do.
require 'json'
require_relative 'missing_constants'

def class_named(name)
  MissingConstants.lookup(name)
rescue NameError
  MissingConstants.define_path(name)
end

def value(index)
  case index % 3
  when 0 then index
  when 1 then "value #{index}"
  else [index, :sym]
  end
end

spec = JSON.parse(File.read(ARGV[0]))
objects = spec['objects'].each_with_index.map do |(name, ivars), k|
  klass = class_named(name)
  obj = klass < Exception ? klass.new("message #{k}") : klass.allocate
  obj.set_backtrace(["file.rb:#{k}"]) if obj.is_a?(Exception)
  ivars.each_with_index { |ivar, i| obj.instance_variable_set(ivar, value(i)) }
  obj
end
dumps = objects.map { |obj| Marshal.dump(obj) } << Marshal.dump(objects)
# a Struct class is redefined for each member list: dumped at once
dumps += spec['structs'].map do |name, members|
  class_named(name)
  MissingConstants.replace(name, Struct.new(*members.map(&:to_sym)))
  Marshal.dump(MissingConstants.lookup(name).new(*members.each_index.map { |i| value(i) }))
end
File.open(ARGV[1], 'wb') do |io|
  dumps.each do |data|
    io.write([data.size].pack('L<'))
    io.write(data)
  end
end
