-- Ball-dribbling (dribble_common.lua) from starts nobody trained on: the held-out set for the
-- models dribble.lua and dribble_fsbf.lua train from the authors' fixed start (the same state,
-- so `fsrl-train evaluate -s scripts/dribble_random_starts.lua MODEL` takes either).
local dribble = import "dribble_common"

dribble.declare {
  name = "dribble_random_starts",
  summary = "dribble.lua from random starts (robot 5.5 to 6.5 m out, ball 0.1 to 0.35 m ahead)",
  basis = { kernel = "box" },
  start = dribble.random_start,
}

return dribble
