-- dribble_fsbf.lua with vx's fault penalty per threshold (as dribble_per_threshold.lua).
local dribble = import "dribble_common"

dribble.declare {
  name = "dribble_fsbf_per_threshold",
  summary = "dribble_fsbf.lua, vx's fault penalty per threshold (GetReward.m's formula as it reads)",
  basis = { kernel = "gaussian3sigma", sigma = 0.5, width = 3 },
  start = dribble.authors_start,
  vx_penalty = "per_threshold",
}

return dribble
