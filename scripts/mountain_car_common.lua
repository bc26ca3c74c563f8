-- Shared by the 3-D Mountain Car scenarios (Leottau, Ruiz-del-Solar and Babuska 2018), the
-- learner's check against the authors' published runs. Loaded with import "mountain_car_common".
-- The settings are those of the authors' MATLAB code (repository dleottau/Thesis-DRL,
-- 3D-MountainCar/: MC3D_run.m, MountainCarDemo.m, Episode.m, UpdateSARSA.m, GetReward.m,
-- GetBestAction.m), read by hand; docs/results.md lists them.

local M = {}

-- The published set-up: RBF cores 9, 6, 9, 6 over x, vx, y, vy (MC3D_run.m's 8, 5, 8, 5
-- intervals; sigma half the spacing; the full Gaussian).
M.state = {
  continuous { name = "x",  min = -1.2,  max = 0.6,  cores = 9 },
  continuous { name = "vx", min = -0.07, max = 0.07, cores = 6 },
  continuous { name = "y",  min = -1.2,  max = 0.6,  cores = 9 },
  continuous { name = "vy", min = -0.07, max = 0.07, cores = 6 },
}

-- The authors' learning: alpha 0.2, gamma 0.99, lambda 0.95; epsilon 0.06 x 0.99^episode;
-- accumulating traces over the kernel products while Q divides by their sum; the TD target
-- bootstraps at the goal and at the step cap as at any step; greedy ties broken at random;
-- 300 episodes per run.
function M.learning(overrides)
  local l = {
    alpha = 0.2, gamma = 0.99, lambda = 0.95,
    epsilon = 0.06, epsilon_factor = 0.99,
    traces = "accumulating", trace_features = "unnormalised",
    bootstrap_at_terminal = true, bootstrap_at_cap = true,
    greedy_ties = "random",
    episodes = 300,
  }
  for k, v in pairs(overrides or {}) do l[k] = v end
  return l
end

-- The published start: the bottom of the valley, at rest.
function M.reset(rng, world)
  return { x = -math.pi / 6, vx = 0, y = -math.pi / 6, vy = 0 }
end

function M.features(obs) return { obs.x, obs.vx, obs.y, obs.vy } end

-- C-RL (GetReward.m): -1 per step, 0 on reaching the goal (x >= 0.5 and y >= 0.5); the
-- environment ends an episode after 5,000 steps.
function M.reward(obs, event)
  if event.goal then return 0 end
  return -1
end

-- D-RL (GetReward.m): one reward per agent, each -1 until its own axis is past 0.5.
function M.reward_per_axis(obs, event)
  return { fx = obs.x >= 0.5 and 0 or -1, fy = obs.y >= 0.5 and 0 or -1 }
end

function M.terminal(obs, event) return event.goal end

return M
