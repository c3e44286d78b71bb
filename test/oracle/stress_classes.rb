# Test classes of the generated stress corpus (not Roby's).
module Stress
  Point = Struct.new(:x, :y, :label)
  class Thing
    def initialize(a, b)
      @a = a
      @b = b
    end
  end
  class Tagged < String; end
  class List < Array; end
  class Table < Hash; end
  module Mixin; end
end
