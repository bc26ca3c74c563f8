-- dribble.lua (the authors' table and settings) with one change to their reward: a failing step
-- (the ball lost beside or behind the robot, off the field, behind the start) costs every agent
-- -100 (= -1 / (1 - gamma): a lifetime of their -1 per step). Their GetReward.m has no such
-- penalty, so ending the episode cuts short a stream of negative rewards; with it, every trial
-- of the table learns to dribble (docs/results.md, "Ball-dribbling").
local dribble = import "dribble_common"

dribble.declare {
  name = "dribble_failure_penalty",
  summary = "dribble.lua, a failure costing every agent -100",
  basis = { kernel = "box" },
  start = dribble.authors_start,
  failure_reward = -100,
}

return dribble
