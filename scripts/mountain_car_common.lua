-- Shared by the 3-D Mountain Car scenarios (Leottau, Ruiz-del-Solar and Babuska 2018), the
-- learner's validation against published results. Loaded with import "mountain_car_common".

local M = {}

-- The published set-up: RBF cores 9, 6, 9, 6 over x, vx, y, vy (sigma half the spacing).
M.state = {
  continuous { name = "x",  min = -1.2,  max = 0.6,  cores = 9 },
  continuous { name = "vx", min = -0.07, max = 0.07, cores = 6 },
  continuous { name = "y",  min = -1.2,  max = 0.6,  cores = 9 },
  continuous { name = "vy", min = -0.07, max = 0.07, cores = 6 },
}

-- The published start: the bottom of the valley, at rest.
function M.reset(rng, world)
  return { x = -math.pi / 6, vx = 0, y = -math.pi / 6, vy = 0 }
end

function M.features(obs) return { obs.x, obs.vx, obs.y, obs.vy } end

-- -1 per step until the goal (x >= 0.5 and y >= 0.5); the environment ends an episode after
-- 5,000 steps.
function M.reward(obs, event) return -1 end

function M.terminal(obs, event) return event.goal end

return M
