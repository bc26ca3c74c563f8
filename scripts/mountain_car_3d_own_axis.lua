-- 3-D Mountain Car, decentralized, each agent observing only its own axis (the authors' DRL1
-- runs: fx sees x and vx, fy sees y and vy; model format v2), with their settings for it
-- (MC3D_run.m: alpha 0.25, lambda 0.8) and one reward per agent.
local car = import "mountain_car_common"

scenario { name = "mountain_car_3d_own_axis", environment = "mountain_car_3d" }
basis { kernel = "gaussian", sigma = 0.5 }
learning(car.learning { alpha = 0.25, lambda = 0.8 })
state(car.state)
agents {
  decomposition = "decentralized",
  agent { name = "fx", values = { -1, 0, 1 }, observes = { "x", "vx" } },
  agent { name = "fy", values = { -1, 0, 1 }, observes = { "y", "vy" } },
}

reset, features, terminal = car.reset, car.features, car.terminal
reward = car.reward_per_axis
