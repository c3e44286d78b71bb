# Stand-ins of Roby's state classes: their _dump payload is the one given.
module Roby
  # A state object whose _dump payload is given.
  class StateSpace
    def initialize(payload)
      @payload = payload
    end

    def _dump(_level)
      @payload
    end
  end

  class StateField < StateSpace; end
end
