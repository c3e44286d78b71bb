# Defines Ruby classes a plain ruby lacks while Marshal.load runs, the way
# Roby's Marshal.load_with_missing_constants does: rescue the error that names
# the missing constant or method, define it, retry. Shared by the oracle and
# the benchmark, so both measure Ruby's own Marshal.load.
module MissingConstants
  # Roby's Builtins::ExceptionDumper::DRoby is an Exception subclass (its
  # message and backtrace are Marshal ivars without '@').
  EXCEPTION_CLASSES = %w[Roby::DRoby::V5::Builtins::ExceptionDumper::DRoby].freeze

  def self.define_path(path)
    names = path.split('::')
    last = names.pop
    base = names.inject(Object) do |mod, name|
      if mod.const_defined?(name, false) then mod.const_get(name, false)
      else mod.const_set(name, Module.new)
      end
    end
    superclass = EXCEPTION_CLASSES.include?(path) ? Exception : Object
    base.const_set(last, Class.new(superclass))
  end

  def self.replace(path, klass)
    names = path.split('::')
    last = names.pop
    base = names.inject(Object) { |mod, name| mod.const_get(name, false) }
    base.send(:remove_const, last)
    base.const_set(last, klass)
  end

  def self.lookup(path)
    path.split('::').inject(Object) { |mod, name| mod.const_get(name, false) }
  end

  # A Struct's members are found from Ruby's own compatibility errors: its
  # size by growing it from one member (the first size error of a load
  # starts over: the dump may have fewer members than the last one), then
  # each name where the dump has another (swapped if it is already there).
  def self.fix_struct(path, message, restart)
    klass = lookup(path)
    members = klass < Struct ? klass.members : []
    case message
    when /not a struct/ then members = [:m0]
    when /struct size differs/ then members = restart ? [:m0] : members + [:"m#{members.size}"]
    when /\(:(\w+) for :(\w+)\)/
      found = Regexp.last_match(1).to_sym
      at = members.index(Regexp.last_match(2).to_sym)
      members[members.index(found)] = members[at] if members.include?(found)
      members[at] = found
    end
    replace(path, Struct.new(*members))
  end

  # Define what a load error says is missing.
  def self.fix(error, resized) # rubocop:disable Metrics
    case error.message
    when %r{undefined class/module ([\w:]+)}
      define_path(Regexp.last_match(1))
    when /class (\S+) needs to have method `_load'/
      lookup(Regexp.last_match(1)).define_singleton_method(:_load) do |payload|
        obj = allocate
        obj.instance_variable_set(:@__payload, payload)
        obj
      end
    when /instance of (\S+) needs to have method `marshal_load'/
      lookup(Regexp.last_match(1)).define_method(:marshal_load) do |d|
        @__data = d
      end
    when /(?:class|struct) (\S+) (?:not a struct|not compatible)/
      fix_struct(Regexp.last_match(1), error.message, !resized && error.message.include?('size'))
    else raise error
    end
  end

  def self.load(data)
    resized = false
    begin
      Marshal.load(data)
    rescue ArgumentError, TypeError => e
      fix(e, resized)
      resized ||= e.message.include?('struct size differs')
      retry
    end
  end
end
