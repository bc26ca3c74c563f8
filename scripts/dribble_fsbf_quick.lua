-- dribble_fsbf.lua with the step size the Gaussians' features want: alpha 1.0 instead of the
-- authors' 0.2, chosen for a table's single active cell (each normalised feature takes a share of
-- the step: the best of a sweep of 0.2 to 1.0 over 25 trials each, confirmed on 25 fresh seeds:
-- docs/results.md, "Ball-dribbling").
local dribble = import "dribble_common"

dribble.declare {
  name = "dribble_fsbf_quick",
  summary = "D-RL over 13 x 9 x 9 3-sigma Gaussians, softmax 11 (decay 7), alpha 1.0, lambda 0.8",
  basis = { kernel = "gaussian3sigma", sigma = 0.5, width = 3 },
  start = dribble.authors_start,
  alpha = 1.0,
}

return dribble
