# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.
#
# Text an attacker would put in a log: markup, script, quotes, line breaks,
# characters XML forbids, invalid UTF-8, long strings. mutate.rb's `hostile`
# mutation writes them into every String of a real log, and every Symbol a
# reader shows as text (argument names, Symbol argument values, exception
# modes, the symbols of a task's own events): each gets every payload, in an
# order rotated from one to the next (outputs cut long text: each payload
# comes first somewhere), before what it held (the same text gets the same
# payloads: names stay apart, a group's start and end still pair up).
# Strings are in turn valid UTF-8 (without the invalid payloads), invalid
# UTF-8 and binary.
#
# A payload that runs sets window.__pwned (or document.title): the tests open
# every page and picture and check that none did.

VALID = [
  '<script>window.__pwned=1;document.title="pwned"</script>',
  'x"/><script>window.__pwned=2</script><g a="',
  "x'/><svg onload='window.__pwned=3'>",
  '"><img src=x onerror="window.__pwned=4">',
  '<a href="javascript:window.__pwned=5">javascript:window.__pwned=5</a>',
  '<!--<script>window.__pwned=6</script>',
  '<![CDATA[<script>window.__pwned=7</script>]]>',
  '</script><script>window.__pwned=8</script>',
  '</title></text></svg><script>window.__pwned=9</script>',
  "back\\slash \\\" \\u2028 \\n ' \" `${window.__pwned=10}`",
  "line\u2028sep\u2029para\nnew\rreturn\ttab\n0000000000000099 T forged\n",
  "nul\x00ctl\x01\x08\x0b\x0c\x1b\x7f nonchar\u{FFFE}\u{FFFF} &#0; &amp; &lt;",
  "#{'<i>long</i>' * 250}<script>window.__pwned=11</script>"
].freeze
INVALID = [
  "\xFF\xFE\xED\xA0\x80<script>window.__pwned=12</script>".b,
  "\xC3\xA9\xFF<b onmouseover=window.__pwned=13>".b
].freeze
ENCODINGS = [Encoding::UTF_8, Encoding::UTF_8, Encoding::BINARY].freeze
# the symbols Roby gives a task's life cycle: the plan model follows them
LIFE_CYCLE = %i[start stop success failed internal_error aborted updated_data
                poll_transition].freeze

class Hostile
  def initialize
    @text = {}
    @symbols = {}
  end

  def payloads(list, key) = list.rotate(key).map(&:b).join(' '.b)

  # the same original text gets the same payloads, wherever it is
  def text(str)
    @text[[str.b, str.encoding]] ||= begin
      key = @text.size
      list = key % 3 == 0 ? VALID : VALID + INVALID
      (payloads(list, key) + str.b).force_encoding(ENCODINGS[key % 3])
    end
  end

  def symbol(sym)
    @symbols[sym] ||= (payloads(VALID, @symbols.size) + sym.to_s.b).force_encoding('UTF-8').to_sym
  end

  def symbols_in(value)
    case value
    when Symbol then symbol(value)
    when Array then value.map { |v| symbols_in(v) }
    when Hash then value.to_h { |k, v| [symbols_in(k), symbols_in(v)] }
    else value
    end
  end

  # every String, in place (a String the dump links to twice stays one object),
  # an exception's message too (not an ivar Ruby lists); not the raw _dump
  # payload of a stand-in class, which is bytes of Marshal, not text
  def strings(chunks)
    done = {}
    chunks.each do |c|
      each_object(c) do |o|
        payload = o.instance_variable_get(:@__payload) if o.instance_variable_defined?(:@__payload)
        done[payload.object_id] = true if payload
      end
    end
    seen = {}
    chunks.each do |c|
      each_object(c, seen) do |o|
        o = o.message if o.is_a?(Exception)
        next unless o.instance_of?(String) && !o.frozen? && !done[o.object_id]

        done[o.object_id] = true
        o.replace(text(o))
      end
    end
  end

  def arguments(chunks)
    chunks.each do |c|
      each_object(c) do |o|
        next unless o.instance_variable_defined?(:@arguments)

        args = o.instance_variable_get(:@arguments)
        o.instance_variable_set(:@arguments, symbols_in(args)) if args.is_a?(Hash)
      end
    end
  end

  def event_symbols(chunks)
    chunks.each do |c|
      each_object(c) do |o|
        next unless o.class.name.to_s.end_with?('TaskEventGeneratorDumper::DRoby')

        sym = o.instance_variable_get(:@symbol)
        o.instance_variable_set(:@symbol, symbol(sym)) if sym.is_a?(Symbol) && !LIFE_CYCLE.include?(sym)
      end
    end
  end

  def modes(chunks)
    messages(chunks).each do |ci, mi|
      next unless chunks[ci][mi * 4] == :exception_notification

      args = args_of(chunks, ci, mi)
      args[1] = symbol(args[1]) if args[1].is_a?(Symbol)
    end
  end

  def apply(chunks)
    strings(chunks)
    arguments(chunks)
    event_symbols(chunks)
    modes(chunks)
    chunks
  end
end

