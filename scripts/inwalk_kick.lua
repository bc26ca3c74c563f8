-- The in-walk kick, the paper's proposed model (section 4.2, Table 1): rho, gamma and phi seen
-- from the robot's centre, phaseType, one decision per gait half-step, three agents (vx, vy,
-- vtheta) learning in parallel with the same reward (equation 5).
local kick = import "inwalk_kick_common"

scenario {
  name = "inwalk_kick",
  environment = "inwalk_kick",
  decision = "half_step",
}

basis { kernel = "gaussian3sigma", sigma = 0.5, width = 3 }  -- Table 2; the best FSBF of Figure 5

learning { alpha = 0.1, gamma = 0.99, lambda = 0.9, decay = 15, episodes = 1500 }  -- Table 2

state {
  continuous { name = "rho",   unit = "mm",  min = 0,   max = 800, cores = 15 },
  continuous { name = "gamma", unit = "deg", min = -70, max = 70,  cores = 11 },
  continuous { name = "phi",   unit = "deg", min = -90, max = 90,  cores = 13 },
  discrete   { name = "phaseType", values = 2 },
}

agents {
  decomposition = "decentralized",
  agent { name = "vx",     unit = "mm/s",  min = 0,   max = 120, count = 16 },
  agent { name = "vy",     unit = "mm/s",  min = -70, max = 70,  count = 15 },
  agent { name = "vtheta", unit = "deg/s", min = -30, max = 30,  count = 17 },
}

function reset(rng, world)
  return kick.reset(rng, world)
end

function features(obs)
  local rho, gamma, phi = kick.centre(obs)
  return { rho, gamma, phi, obs.phase_type }
end

function reward(obs, event)
  local rho, gamma, phi = kick.centre(obs)
  return kick.reward(rho, gamma, phi, event)
end

function terminal(obs, event)
  return kick.terminal(event)
end

-- A variant scenario can import this one and change its parameters (inwalk_kick_k500.lua).
return kick
