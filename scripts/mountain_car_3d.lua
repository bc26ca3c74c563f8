-- 3-D Mountain Car, decentralized: one agent per axis (push -1, 0, +1), full observability, one
-- reward per agent (the authors' DRL2 runs).
local car = import "mountain_car_common"

scenario { name = "mountain_car_3d", environment = "mountain_car_3d" }
basis { kernel = "gaussian", sigma = 0.5 }
learning(car.learning())
state(car.state)
agents {
  decomposition = "decentralized",
  agent { name = "fx", values = { -1, 0, 1 } },
  agent { name = "fy", values = { -1, 0, 1 } },
}

reset, features, terminal = car.reset, car.features, car.terminal
reward = car.reward_per_axis
