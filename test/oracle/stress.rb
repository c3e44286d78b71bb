# Writes a stress corpus: COUNT size-prefixed Marshal dumps of random nested
# values of every Marshal type, with repeated objects, strings, symbols and
# Times sharing a zone, so that object and symbol links are exercised.
#
#   ruby stress.rb OUT COUNT SEED
require 'set'
require_relative 'stress_classes'

class Gen
  def initialize(seed)
    @rng = Random.new(seed)
    @pool = []
    @zone_time = Time.at(1_700_000_000, 123_456_789, :nsec).localtime('+02:00')
  end

  def pick(list) = list[@rng.rand(list.size)]

  def string
    case @rng.rand(5)
    when 0 then "utf8 é #{@rng.rand(1000)}"
    when 1 then "ascii #{@rng.rand(100)}".encode('US-ASCII')
    when 2 then [@rng.rand(256), 0, 255, 1].pack('C*').b
    when 3 then "latin \xE9".force_encoding('ISO-8859-1')
    else "x" * @rng.rand(300)
    end
  end

  def time
    case @rng.rand(4)
    when 0 then Time.at(@rng.rand(2_000_000_000), @rng.rand(1_000_000_000), :nsec).utc
    when 1 then Time.at(@rng.rand(2_000_000_000), @rng.rand(1_000_000), :usec).localtime('-05:00')
    when 2 then @zone_time + @rng.rand(1000)
    else Time.at(Rational(@rng.rand(10**12), 3)).utc
    end
  end

  def scalar # rubocop:disable Metrics
    case @rng.rand(22)
    when 0 then nil
    when 1 then true
    when 2 then false
    when 3 then @rng.rand(-300..300)
    when 4 then pick([0, 122, 123, -123, -124, 255, 256, -256, -257, 2**16, 2**24 - 1, 2**30 - 1, -(2**30)])
    when 5 then pick([2**30, -(2**30) - 1, 2**64, -(2**70) - 12_345, 2**200 + 7])
    when 6 then pick([0.0, -0.0, 1.5, -2.25, 1e-300, 1.5e300, Float::INFINITY, -Float::INFINITY, Float::NAN, 0.1, 1.0 / 3])
    when 7 then pick(%i[a b sym_c éte])
    when 8 then string
    when 9 then time
    when 10 then Rational(@rng.rand(-50..50), @rng.rand(1..9))
    when 11 then Complex(@rng.rand(10), @rng.rand(10))
    when 12 then pick([/ab+c/i, /x.y/m, Regexp.new('é+'), /plain/])
    when 13 then pick([String, Kernel, Stress::Thing, Comparable])
    when 14 then (1..@rng.rand(10))
    when 15 then ('a'...'z')
    when 16 then @pool.empty? ? nil : pick(@pool)
    when 17 then Stress::Tagged.new("tag #{@rng.rand(9)}")
    when 18 then RuntimeError.new("boom #{@rng.rand(9)}")
    when 19 then Stress::Point.new(@rng.rand(5), 1.5, :p)
    when 20 then ''.dup.extend(Stress::Mixin)
    else @rng.rand(2**40)
    end
  end

  def value(depth)
    return scalar if depth > 4 || @rng.rand < 0.45

    v = case @rng.rand(7)
        when 0 then Array.new(@rng.rand(6)) { value(depth + 1) }
        when 1 then Array.new(@rng.rand(4)).to_h { [value(depth + 1), value(depth + 1)] }
        when 2
          h = Hash.new(value(depth + 1))
          h[:k] = value(depth + 1)
          h
        when 3 then Set.new(Array.new(@rng.rand(4)) { scalar })
        when 4 then Stress::Thing.new(value(depth + 1), value(depth + 1))
        when 5 then Stress::List.new([value(depth + 1)])
        else Stress::Table[{ 'k' => value(depth + 1) }]
        end
    @pool << v if @rng.rand < 0.3
    v
  end
end

out, count, seed = ARGV
gen = Gen.new(Integer(seed))
File.open(out, 'wb') do |io|
  Integer(count).times do
    v = gen.value(0)
    v = [v, v, gen.time, gen.time] if gen.pick([true, false])
    data = Marshal.dump(v)
    io.write([data.size].pack('L<'))
    io.write(data)
  end
end
