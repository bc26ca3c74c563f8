-- 3-D Mountain Car, centralized over 5 joint actions: no push, or one axis pushed either way
-- (the authors' ac5 runs, with alpha 0.25).
local car = import "mountain_car_common"

scenario { name = "mountain_car_3d_crl5", environment = "mountain_car_3d" }
basis { kernel = "gaussian", sigma = 0.5 }
learning(car.learning { alpha = 0.25 })
state(car.state)
agents {
  decomposition = "centralized",
  joint = { {0, 0}, {-1, 0}, {1, 0}, {0, -1}, {0, 1} },
  agent { name = "fx", values = { -1, 0, 1 } },
  agent { name = "fy", values = { -1, 0, 1 } },
}

-- The four functions are the module's.
reset, features, reward, terminal = car.reset, car.features, car.reward, car.terminal
