-- dribble.lua with vx's fault penalty as GetReward.m's formula reads (each excess over its own
-- threshold, sum(over x / th)) instead of as MATLAB evaluates it (dribble_common.lua): the
-- angles then cost vx as much as rho does.
local dribble = import "dribble_common"

dribble.declare {
  name = "dribble_per_threshold",
  summary = "dribble.lua, vx's fault penalty per threshold (GetReward.m's formula as it reads)",
  basis = { kernel = "box" },
  start = dribble.authors_start,
  vx_penalty = "per_threshold",
}

return dribble
