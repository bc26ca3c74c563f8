-- The base ball-pushing model the paper compares against (Figure 4): rho, gamma and phi seen
-- from the foot a hand-made foot selector picks, a fixed 0.2 s decision step (the walk engine
-- still reads commands once per half-step), no phaseType.
local kick = import "inwalk_kick_common"

scenario {
  name = "inwalk_kick_base",
  environment = "inwalk_kick",
  decision = 0.2,
  summary = kick.summary(),
}

basis { kernel = "gaussian3sigma", sigma = 0.5, width = 3 }

learning { alpha = 0.1, gamma = 0.99, lambda = 0.9, decay = 15, episodes = 1500 }

state {
  continuous { name = "rho",   unit = "mm",  min = 0,   max = 800, cores = 15 },
  continuous { name = "gamma", unit = "deg", min = -70, max = 70,  cores = 11 },
  continuous { name = "phi",   unit = "deg", min = -90, max = 90,  cores = 13 },
}

agents {
  decomposition = "decentralized",
  agent { name = "vx",     unit = "mm/s",  min = 0,   max = 120, count = 16 },
  agent { name = "vy",     unit = "mm/s",  min = -70, max = 70,  count = 15 },
  agent { name = "vtheta", unit = "deg/s", min = -30, max = 30,  count = 17 },
}

-- The foot selector: the foot on the side where the ball is, seen from the robot's centre;
-- the state is seen from that foot, with the robot's heading.
local function from_selected_foot(obs)
  local _, gamma = kick.centre(obs)
  local foot = gamma >= 0 and obs.left_foot or obs.right_foot
  return kick.geometry(foot.x, foot.y, obs.robot.theta, obs.ball, obs.target)
end

function reset(rng, world)
  return kick.reset(rng, world)
end

function features(obs)
  local rho, gamma, phi = from_selected_foot(obs)
  return { rho, gamma, phi }
end

function reward(obs, event)
  local rho, gamma, phi = from_selected_foot(obs)
  return kick.reward(rho, gamma, phi, event)
end

function terminal(obs, event)
  return kick.terminal(event)
end
