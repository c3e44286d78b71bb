# The Ruby oracle: decodes every size-prefixed Marshal chunk of a file with
# Ruby's own Marshal.load and prints one canonical JSON line per chunk, in the
# form of roby_log_bridge/droby/canonical.py.
#
#   ruby canonical.rb FILE OFFSET [CLASSES.rb]
#
# OFFSET is where the first size prefix is (0 for a stress corpus, 11 for a
# Roby log: its options chunk comes first). CLASSES.rb defines the test
# classes of a stress corpus; Roby's classes are defined on the fly.
require 'json'
require 'set'
require_relative 'missing_constants'

module Canonical
  STATE_CLASSES = %w[Roby::StateSpace Roby::StateField].freeze

  def self.float(f)
    return { '_float' => 'nan' } if f.nan?
    return { '_float' => f > 0 ? 'inf' : '-inf' } if f.infinite?
    return { '_float' => '-0.0' } if f.zero? && (1.0 / f).negative?

    f
  end

  def self.string(s)
    enc = s.encoding
    if enc == Encoding::UTF_8 && s.valid_encoding? then s
    elsif enc == Encoding::ASCII_8BIT || !s.valid_encoding? || enc == Encoding::UTF_8
      { '_bytes_hex' => s.b.unpack1('H*'), 'encoding' => enc.name }
    else { '_str' => s.encode('UTF-8'), 'encoding' => enc.name }
    end
  end

  def self.ivars(obj, names)
    names.to_h { |n| [n.to_s, of(obj.instance_variable_get(n))] }
  end

  def self.time(t)
    out = { '_time' => [t.to_i, t.usec], 'nsec' => t.nsec, 'utc_offset' => t.utc_offset,
            'utc' => t.utc?, 'zone' => t.zone }
    sub = t.subsec
    out['subsec'] = [sub.numerator, sub.denominator] if (sub * 1_000_000_000).denominator != 1
    out
  end

  def self.state(obj)
    members, = Marshal.load(obj.instance_variable_get(:@__payload))
    members.to_h { |name, dumped| [name.to_s, of(MissingConstants.load(dumped))] }
  end

  def self.user_ivars(obj, skip)
    names = obj.instance_variables - skip
    out = ivars(obj, names)
    names.empty? ? nil : out
  end

  def self.object(obj)
    klass = obj.class
    if obj.instance_variable_defined?(:@__payload)
      payload = obj.instance_variable_get(:@__payload)
      out = { '_userdef' => klass.name, 'payload_hex' => payload.b.unpack1('H*'),
              'ivars' => {} }
      out['fields'] = state(obj) if STATE_CLASSES.include?(klass.name)
      return out
    end
    if obj.instance_variable_defined?(:@__data)
      return { '_usermarshal' => klass.name, 'data' => of(obj.instance_variable_get(:@__data)) }
    end

    out = ivars(obj, obj.instance_variables)
    if obj.is_a?(Exception)
      out['mesg'] = of(obj.message)
      out['bt'] = of(obj.backtrace)
    end
    { '_object' => klass.name, 'ivars' => out }
  end

  # Values of a user subclass (C), or with extra ivars (I), are wrapped.
  def self.wrap(obj, base, value)
    extra = obj.instance_variables
    out = obj.class == base ? value : { '_user_class' => obj.class.name, 'value' => value }
    extra.empty? ? out : { '_ivars' => ivars(obj, extra), 'value' => out }
  end

  def self.extended(obj)
    return if obj.frozen? || obj.is_a?(Module)

    mods = obj.singleton_class.included_modules - obj.class.included_modules
    mods.empty? ? nil : mods
  end

  def self.of(obj)
    mods = extended(obj)
    return of_plain(obj) unless mods

    { '_extended' => mods.map(&:name), 'value' => of_plain(obj) }
  end

  def self.of_plain(obj) # rubocop:disable Metrics
    case obj
    when nil, true, false, Integer then obj
    when Float then float(obj)
    when Symbol then { '_sym' => obj.to_s }
    when String then wrap(obj, String, string(obj))
    when Array then wrap(obj, Array, obj.map { |v| of(v) })
    when Hash
      out = { '_hash' => obj.map { |k, v| [of(k), of(v)] } }
      out['default'] = of(obj.default) unless obj.default.nil?
      wrap(obj, Hash, out)
    when Set then { '_set' => obj.map { |v| of(v) } }
    when Time then time(obj)
    when Rational then { '_rational' => [obj.numerator, obj.denominator] }
    when Complex then { '_usermarshal' => 'Complex', 'data' => [of(obj.real), of(obj.imaginary)] }
    when Range then { '_range' => [of(obj.begin), of(obj.end), obj.exclude_end?] }
    when Regexp then wrap(obj, Regexp, { '_regexp' => string(obj.source), 'options' => obj.options })
    when Class then { '_module' => obj.name, 'kind' => 'class' }
    when Module then { '_module' => obj.name, 'kind' => 'module' }
    when Struct
      { '_struct' => obj.class.name,
        'members' => obj.each_pair.to_h { |k, v| [k.to_s, of(v)] } }
    else object(obj)
    end
  end
end

path, offset, classes = ARGV
require File.expand_path(classes) if classes
File.open(path, 'rb') do |io|
  io.seek(Integer(offset))
  while (head = io.read(4)) && head.size == 4
    data = io.read(head.unpack1('L<'))
    $stdout.puts JSON.generate(Canonical.of(MissingConstants.load(data)))
  end
end
