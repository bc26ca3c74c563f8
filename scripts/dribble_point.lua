-- The authors' dribbling in the authors' own world: their kinematic point robot and ball
-- (environment "point_field", their mov.c; docs/simulator.md), their table and settings
-- (dribble.lua's), their acceleration limits, walk, perception and push noise, decisions every
-- 0.2 s, vx rewarded for the speed it asks for, as their Episode.m runs it. For comparing fsrl's
-- learner with their prototype in the same world (docs/results.md, "Ball-dribbling").
local dribble = import "dribble_common"

dribble.declare {
  name = "dribble_point",
  summary = "dribble.lua in the authors' kinematic world (point_field), their limits and noise",
  environment = "point_field",
  basis = { kernel = "box" },
  start = dribble.authors_start,
  limits = dribble.authors_limits,
  requested_speed = true,
}

return dribble
