-- Ball-dribbling as the authors learned it (dribble_common.lua): their 13 x 9 x 9 table of
-- nearest nodes (the box kernel, one cell per node), their fixed start.
local dribble = import "dribble_common"

dribble.declare {
  name = "dribble",
  summary = "D-RL over a 13 x 9 x 9 table, softmax 11 (decay 7), alpha 0.2, lambda 0.8",
  basis = { kernel = "box" },
  start = dribble.authors_start,
}

return dribble
