# Values whose Marshal links make them large or deep once expanded, dumped by
# Ruby's own Marshal.dump: one line per value, its name and its dump in hex.
#
#   ruby bombs.rb

require_relative 'state_space'

# Arrays of WIDTH links to the level below, LEVELS deep: WIDTH**LEVELS values.
def wide(levels, width = 10)
  v = [1]
  levels.times { v = [v] * width }
  v
end

# Hashes of WIDTH keys sharing the level below.
def wide_hash(levels, width = 10)
  v = { a: 1 }
  levels.times { v = (0...width).to_h { |k| [k, v] } }
  v
end

# Arrays each holding the one before it, all defined at depth 2: the last,
# links expanded, is LENGTH deep.
def chain(length)
  links = [[0]]
  (length - 1).times { links << [links.last] }
  links
end

# A StateSpace as Roby dumps one: its fields, each a Marshal dump, in its payload.
def state(value)
  Roby::StateSpace.new(Marshal.dump([[['x', Marshal.dump(value)]], nil]))
end

def self_array
  a = [1]
  a << a
  a
end

def self_hash
  h = { a: 1 }
  h[:me] = h
  h
end

def self_key
  h = {}
  h[h] = 1
  h
end

def self_object
  o = Object.new
  o.instance_variable_set(:@me, [o])
  o
end

VALUES = {
  'wide_5' => -> { wide(5) }, 'wide_6' => -> { wide(6) }, 'wide_10' => -> { wide(10) },
  'wide_hash_5' => -> { wide_hash(5) }, 'wide_hash_6' => -> { wide_hash(6) },
  'chain_150' => -> { chain(150) }, 'chain_250' => -> { chain(250) },
  'state_wide_5' => -> { [state(wide(5))] }, 'state_wide_6' => -> { [state(wide(6))] },
  'state_chain_250' => -> { state(chain(250)) },
  'self_array' => -> { self_array }, 'self_hash' => -> { self_hash },
  'self_key' => -> { self_key }, 'self_object' => -> { self_object },
  'self_deep' => -> { [[[[self_array]]]] }
}.freeze

VALUES.each { |name, make| puts "#{name} #{Marshal.dump(make.call).unpack1('H*')}" }
