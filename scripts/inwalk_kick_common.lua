-- Shared by the in-walk kick scenarios (inwalk_kick.lua, inwalk_kick_sharp.lua,
-- inwalk_kick_base.lua): the geometry of the ball-pushing state, the paper's reward (equation 5),
-- the episode start of section 5.1, the termination rules, and the paper's proposed model as one
-- declaration (M.proposed). Loaded with import "inwalk_kick_common".
--
-- Units: the world speaks metres and radians; the state speaks millimetres and degrees.

local M = {}

-- Reward parameters: the paper's Table 2 (K, psi0, alpha0) and its state ranges as the
-- normalisers of the approach reward. A variant sets them before declaring (M.proposed).
M.K, M.psi0, M.alpha0 = 50, 300, 14           -- -, mm, deg
M.rho_max, M.gamma_max, M.phi_max = 800, 70, 90

-- The scenario's summary line (plot titles): the touch reward's parameters now.
function M.summary()
  return string.format("K = %g, psi0 = %g mm, alpha0 = %g deg", M.K, M.psi0, M.alpha0)
end

local deg = 180 / math.pi

local function wrap(a)  -- to (-180, 180] degrees
  a = math.fmod(a + 180, 360)
  if a <= 0 then a = a + 360 end
  return a - 180
end
M.wrap = wrap

-- rho [mm], gamma [deg], phi [deg] of the ball seen from a point (x, y) [m] heading theta
-- [rad], with `target` the kick target. rho: distance to the ball; gamma: bearing of the ball
-- from the heading; phi: angle between the point-to-ball line and the ball-to-target line (0
-- when point, ball and target are aligned).
function M.geometry(x, y, theta, ball, target)
  local dx, dy = ball.x - x, ball.y - y
  local to_ball = math.atan(dy, dx) * deg
  local rho = math.sqrt(dx * dx + dy * dy) * 1000
  local gamma = wrap(to_ball - theta * deg)
  local phi = wrap(math.atan(target.y - ball.y, target.x - ball.x) * deg - to_ball)
  return rho, gamma, phi
end

-- The paper's section 5.1: the ball 1.5 m from the target, the robot 1 m from the ball and
-- facing it, with |phi| < phi_max.
function M.reset(rng, world)
  local ball = { x = 1.5, y = 0.0 }
  local target = { x = 0.0, y = 0.0 }
  local phi = rng:uniform(-M.phi_max, M.phi_max) / deg
  local heading = math.atan(target.y - ball.y, target.x - ball.x) - phi  -- robot -> ball
  local robot = { x = ball.x - math.cos(heading), y = ball.y - math.sin(heading), theta = heading }
  return { robot = robot, ball = ball, target = target }
end

-- From the robot's centre (the proposed model).
function M.centre(obs)
  local r = obs.robot
  return M.geometry(r.x, r.y, r.theta, obs.ball, obs.target)
end

-- Equation 5. On a touch the world gives psi_error [m] and alpha_error [rad].
function M.reward(rho, gamma, phi, event)
  if event.touched then
    return M.K * math.exp(-event.psi_error * 1000 / M.psi0) * math.exp(-event.alpha_error * deg / M.alpha0)
  end
  return -(rho / M.rho_max + math.abs(phi) / M.phi_max + math.abs(gamma) / M.gamma_max)
end

-- Section 5.1: an episode ends when the ball is touched, the robot or the ball leaves the
-- field, or after 200 s; and when a foot comes down on the ball. (The authors' prototype also
-- ended episodes when the robot turned away from the ball; with the approach reward alone that
-- invites ending episodes early, and training without it evaluated better: docs/results.md.)
function M.terminal(event)
  return event.touched or event.timeout or event.robot_off_field or event.ball_off_field
      or event.stepped_on_ball
end

-- Declares the paper's proposed model (section 4.2, Table 1) and defines its functions: rho,
-- gamma and phi seen from the robot's centre, phaseType, one decision per gait half-step, three
-- agents (vx, vy, vtheta) learning in parallel with the same reward (equation 5, with this
-- module's K, psi0 and alpha0 at the time of each reward). `options.name` names the scenario,
-- `options.basis` replaces keys of Table 2's basis (e.g. kernel, normalised); its other keys
-- replace Table 2's learning parameters (e.g. episodes, traces).
function M.proposed(options)
  scenario {
    name = options.name,
    environment = "inwalk_kick",
    decision = "half_step",
    summary = M.summary(),
  }

  local b = { kernel = "gaussian3sigma", sigma = 0.5, width = 3 }  -- Table 2; the best FSBF of Figure 5
  for key, value in pairs(options.basis or {}) do b[key] = value end
  basis(b)

  local l = { alpha = 0.1, gamma = 0.99, lambda = 0.9, decay = 15, episodes = 1500 }  -- Table 2
  for key, value in pairs(options) do
    if key ~= "name" and key ~= "basis" then l[key] = value end
  end
  learning(l)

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
    return M.reset(rng, world)
  end

  function features(obs)
    local rho, gamma, phi = M.centre(obs)
    return { rho, gamma, phi, obs.phase_type }
  end

  function reward(obs, event)
    local rho, gamma, phi = M.centre(obs)
    return M.reward(rho, gamma, phi, event)
  end

  function terminal(obs, event)
    return M.terminal(event)
  end
end

return M
