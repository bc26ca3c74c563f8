-- Ball-dribbling (dribble_common.lua) over the paper's finite-support basis instead of the
-- authors' table: the 3-sigma truncated Gaussian (sigma half the spacing, as the kick's) on the
-- same 13 x 9 x 9 centres; everything else as dribble.lua.
local dribble = import "dribble_common"

dribble.declare {
  name = "dribble_fsbf",
  summary = "D-RL over 13 x 9 x 9 3-sigma Gaussians, softmax 11 (decay 7), alpha 0.2, lambda 0.8",
  basis = { kernel = "gaussian3sigma", sigma = 0.5, width = 3 },
  start = dribble.authors_start,
}

return dribble
