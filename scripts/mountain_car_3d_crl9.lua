-- 3-D Mountain Car, centralized over the 9 joint actions (every pair of pushes; the environment
-- scales diagonals to 0.707 per axis) (the authors' DRL0 runs).
local car = import "mountain_car_common"

scenario { name = "mountain_car_3d_crl9", environment = "mountain_car_3d" }
basis { kernel = "gaussian", sigma = 0.5 }
learning(car.learning())
state(car.state)
agents {
  decomposition = "centralized",
  agent { name = "fx", values = { -1, 0, 1 } },
  agent { name = "fy", values = { -1, 0, 1 } },
}

-- The four functions are the module's.
reset, features, reward, terminal = car.reset, car.features, car.reward, car.terminal
