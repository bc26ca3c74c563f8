-- dribble.lua (the authors' table, reward and settings) on a faster gait: half-steps of 0.2 s,
-- the authors' decision period, instead of the NAO walk's 0.2625 s, one decision per half-step.
-- Their table is this sensitive to the decision period in their own world too (docs/results.md,
-- "Ball-dribbling": "The decision period").
local dribble = import "dribble_common"

dribble.declare {
  name = "dribble_short_steps",
  summary = "dribble.lua on 0.2 s half-steps (the NAO's 0.2625 s)",
  basis = { kernel = "box" },
  start = dribble.authors_start,
  half_step = 0.2,
}

return dribble
