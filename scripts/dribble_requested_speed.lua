-- Ball-dribbling (dribble_common.lua) as dribble.lua, but vx's reward takes the speed the agent
-- asked for instead of the robot's progress over the step: what the authors' Episode.m hands
-- GetReward.m (the requested Vr_req(1) as the robot's speed). Measured on 4 trials only
-- (docs/results.md, "Ball-dribbling").
local dribble = import "dribble_common"

dribble.declare {
  name = "dribble_requested_speed",
  summary = "dribble.lua with vx rewarded for the speed asked for (the authors' GetReward input)",
  basis = { kernel = "box" },
  start = dribble.authors_start,
  requested_speed = true,
}

return dribble
