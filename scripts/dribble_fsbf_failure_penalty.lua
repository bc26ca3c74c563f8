-- dribble_fsbf_quick.lua (the paper's 3-sigma Gaussians on the authors' centres, alpha 1.0) with
-- dribble_failure_penalty.lua's one change to the authors' reward: a failing step costs every
-- agent -100 (docs/results.md, "Ball-dribbling").
local dribble = import "dribble_common"

dribble.declare {
  name = "dribble_fsbf_failure_penalty",
  summary = "dribble_fsbf_quick.lua, a failure costing every agent -100",
  basis = { kernel = "gaussian3sigma", sigma = 0.5, width = 3 },
  start = dribble.authors_start,
  alpha = 1.0,
  failure_reward = -100,
}

return dribble
