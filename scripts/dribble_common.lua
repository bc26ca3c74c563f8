-- Ball-dribbling, the authors' D-RL setting (repository dleottau/Thesis-DRL, Dribbling/ at
-- revision e52059d: RUN_SCRIPT.m, Episode.m, GetReward.m, mov.c) on the soccer_field world: push
-- the ball 6 m to the line and between the posts, fast and without losing it. The module the
-- dribbling scenarios import (dribble.lua, dribble_fsbf.lua, dribble_random_starts.lua): what it
-- takes from their code and where it differs is in docs/scenario-api.md ("Ball-dribbling").
--
-- Their state: rho (distance to the ball, mm), gamma (the ball's bearing, deg) and phi (the
-- robot-ball-target alignment, deg) on a 13 x 9 x 9 grid (their feature_step 50, 10, 10); 17
-- actions per agent; one reward per agent (GetReward.m); softmax with a decaying temperature
-- (their DRL run "MA1": alpha 0.2, lambda 0.8, softmax 11, decay 7).
local kick = import "inwalk_kick_common"  -- its geometry(x, y, theta, ball, target) and wrap

local M = {}

M.line_x = 0.0          -- the goal line; the robot starts 6 m from it (their maxDistance)
M.start_x = 6.0
M.toe = 0.10            -- m ahead of the robot's centre: where rho is measured from
M.foot_y = -0.05        -- m left of the centre: the dribbling foot (the right one)
-- Where rho, gamma and phi are measured from, ahead of and left of the robot's centre: the
-- biped's dribbling toe on the soccer field; the centre itself on the point field (their robot
-- is a point: the authors' own world, environment "point_field").
M.biped = { ahead = M.toe, left = M.foot_y }
M.point = { ahead = 0, left = 0 }
M.th_max = { 250, 15, 15 }  -- mm, deg, deg: beyond any, the "fault state"
-- Their grid (feature_step 50 mm, 10 and 10 degrees): the state's nodes.
M.grid = { rho = { min = 0, max = 600, cores = 13 }, gamma = { min = -40, max = 40, cores = 9 },
           phi = { min = -40, max = 40, cores = 9 } }
M.vx_max = 100          -- mm/s: their Vr_max(1); speed % is of this
M.angle_factor = 0.3    -- GetReward.m

-- Their noise at their NOISE = 0.1 (RUN_SCRIPT.m; Episode.m): the walked speed times
-- clip(1 + 0.3 randn, 1 -+ NOISE x (0.15, 0.05, 0.03)), one randn per step for the three, and
-- the perceived state times 1 + U(-1, 1) x NOISE x 0.0025. (Their ball noise, mov.c's, is the
-- physical world's own here.) A scenario's `noise` declaration (docs/scenario-api.md).
M.authors_noise = { walk = { vx = 0.015, vy = 0.005, vtheta = 0.003 }, walk_sd = 0.3, perception = 0.00025 }
-- Their ball noise on the point field (mov.c's ran at NOISE 0.1): a push's direction 20 deg x
-- N(0, 0.2^2), its speed 78.24 mm/s x N(0, 0.08^2) (the point field's push_noise).
M.authors_push_noise = { direction = 4.0, speed = 0.0062592 }

-- Their acceleration limits (RUN_SCRIPT.m's maxDeltaV = Vr_max .* [1/3 1/3 1/2] per 0.2 s step),
-- per decision here: an `actuation` declaration (docs/scenario-api.md). Off by default: the walk
-- engine's own limit (a third of each range per half-step) stands for them, and with theirs as
-- well both representations learn worse (docs/results.md).
M.authors_limits = { vx = 100 / 3, vy = 40 / 3, vtheta = 20 }

-- The point `ref` (M.biped, the default, or M.point) of a robot at x, y facing theta.
local function reference_point(x, y, theta, ref)
  ref = ref or M.biped
  local c, s = math.cos(theta), math.sin(theta)
  return x + ref.ahead * c - ref.left * s, y + ref.ahead * s + ref.left * c
end

-- rho, gamma, phi from the point `ref` (the dribbling foot's toe by default).
function M.state(obs, ref)
  local r = obs.robot
  local x, y = reference_point(r.x, r.y, r.theta, ref)
  return kick.geometry(x, y, r.theta, obs.ball, obs.target)
end

-- Their start: the robot 6 m from the line facing it, the ball 0.99 x 250 mm in front of it
-- (of the dribbling foot's toe on the biped: rho 247.5 mm, gamma 0), the target 2 m past the
-- line.
function M.authors_start(rng, world, ref)
  ref = ref or M.biped
  return {
    robot = { x = M.start_x, y = 0.0, theta = math.pi },  -- facing the line: its right is +y
    ball = { x = M.start_x - ref.ahead - 0.2475, y = -ref.left },
    target = { x = M.line_x - 2.0, y = 0.0 },
  }
end

-- Starts nobody trained on (their start is fixed): the robot 5.5 to 6.5 m from the line and up
-- to 1 m to either side, heading up to 20 degrees off the line to the target; the ball 100 to
-- 350 mm from the dribbling foot's toe (the point `ref`), up to 20 degrees off its heading.
function M.random_start(rng, world, ref)
  local target = { x = M.line_x - 2.0, y = 0.0 }
  local x, y = M.start_x + rng:uniform(-0.5, 0.5), rng:uniform(-1.0, 1.0)
  local theta = math.atan(target.y - y, target.x - x) + math.rad(rng:uniform(-20, 20))
  local fx, fy = reference_point(x, y, theta, ref)
  local d, bearing = rng:uniform(0.10, 0.35), theta + math.rad(rng:uniform(-20, 20))
  return {
    robot = { x = x, y = y, theta = theta },
    ball = { x = fx + d * math.cos(bearing), y = fy + d * math.sin(bearing) },
    target = target,
  }
end

-- The ball's bearing and alignment from the robot's centre (their robot is a point): what their
-- failures test, the ball beside or behind the robot.
function M.centre_angles(obs)
  local r = obs.robot
  local _, gamma, phi = kick.geometry(r.x, r.y, r.theta, obs.ball, obs.target)
  return gamma, phi
end

-- Declares a dribbling scenario and defines its functions. options: name, summary, basis (the
-- basis declaration), start (M.authors_start or M.random_start); optional: requested_speed (vx's
-- reward from the speed asked for instead of the one walked: their code's input;
-- dribble_requested_speed.lua), vx_penalty ("as_run", the default: their GetReward.m as MATLAB
-- evaluates it; "per_threshold": as its formula reads, each excess over its own threshold),
-- noise (a noise declaration; default M.authors_noise, false for none), decision ("half_step",
-- the default, or a period in seconds: theirs is 0.2), alpha (the step size; theirs, 0.2, by
-- default), limits (an actuation max_change table, e.g. M.authors_limits), oracle ("world", the
-- default: the scripted dribbler reads the world; "state": the same rule on rho, gamma and phi;
-- "nodes": on the table's nearest node of them, what a policy of the 13 x 9 x 9 table can do),
-- failure_reward (every agent's reward at a failing step instead of GetReward.m's: theirs has
-- no penalty for failing, so ending the episode cuts a stream of negative rewards short),
-- environment ("soccer_field", the default, the biped; "point_field", the authors' own
-- kinematic world: their point robot, rho from its centre, decisions every 0.2 s unless
-- `decision` says otherwise, and their push noise, push_noise: M.authors_push_noise by default,
-- false for none), half_step (the biped's gait half-step in seconds, the walk engine's 0.2625 by
-- default: a world setting of soccer_field, and with decisions once per half-step, the decision
-- period too), world (any of the environment's world settings, e.g. point_field's push_radius;
-- half_step, if given, joins them).
function M.declare(options)
  local environment = options.environment or "soccer_field"
  assert(environment == "soccer_field" or environment == "point_field",
         "environment must be \"soccer_field\" or \"point_field\"")
  local on_point = environment == "point_field"
  local ref = on_point and M.point or M.biped
  assert(options.push_noise == nil or on_point, "push_noise is the point field's")
  local push_noise = options.push_noise == nil and M.authors_push_noise or options.push_noise
  local decision = options.decision or (on_point and 0.2 or "half_step")
  assert(options.half_step == nil or not on_point, "half_step is the biped's (soccer_field)")
  local world = nil
  if options.world or options.half_step then
    world = {}
    for k, v in pairs(options.world or {}) do world[k] = v end
    world.half_step = options.half_step or world.half_step
  end
  scenario {
    name = options.name,
    environment = environment,
    decision = decision,
    summary = options.summary,
    world = world,
  }
  basis(options.basis)
  local noisy = options.noise == nil and M.authors_noise or options.noise
  if noisy then noise(noisy) end
  if options.limits then actuation { max_change = options.limits } end
  assert(options.oracle == nil or options.oracle == "world" or options.oracle == "state" or
         options.oracle == "nodes", "oracle must be \"world\", \"state\" or \"nodes\"")
  local fr = options.failure_reward
  assert(fr == nil or (type(fr) == "number" and fr == fr and math.abs(fr) < math.huge),
         "failure_reward must be a finite number")
  local per_threshold = options.vx_penalty == "per_threshold"
  assert(options.vx_penalty == nil or per_threshold or options.vx_penalty == "as_run",
         "vx_penalty must be \"as_run\" or \"per_threshold\"")
  -- Episode.m updates before it tests for the end: the last step bootstraps from the state
  -- reached, a failure's included (without it, ending early is what agents earning -1 a step
  -- learn).
  learning {
    alpha = options.alpha or 0.2, gamma = 0.99, lambda = 0.8, selection = "softmax", temperature = 11,
    decay = math.log(20) * 7, episodes = 2000, bootstrap_at_terminal = true, bootstrap_at_cap = true,
  }

  state {
    continuous { name = "rho",   unit = "mm",  min = M.grid.rho.min, max = M.grid.rho.max, cores = M.grid.rho.cores },
    continuous { name = "gamma", unit = "deg", min = M.grid.gamma.min, max = M.grid.gamma.max, cores = M.grid.gamma.cores },
    continuous { name = "phi",   unit = "deg", min = M.grid.phi.min, max = M.grid.phi.max, cores = M.grid.phi.cores },
  }

  agents {
    decomposition = "decentralized",
    agent { name = "vx",     unit = "mm/s",  min = 0,   max = 100, count = 17 },
    agent { name = "vy",     unit = "mm/s",  min = -40, max = 40,  count = 17 },
    agent { name = "vtheta", unit = "deg/s", min = -40, max = 40,  count = 17 },
  }

  -- Per episode: where the robot started, the steps, those in the fault state, where the last
  -- step started; a step's duration (a half-step, or the decision period); the world's time
  -- limit.
  local x0, steps, faults, last_x, step_time, time_limit = M.start_x, 0, 0, M.start_x, 0.2625, 200

  function reset(rng, world)
    local start = options.start(rng, world, ref)
    x0, steps, faults, last_x = start.robot.x, 0, 0, start.robot.x
    step_time = type(decision) == "number" and decision or world.half_step
    time_limit = world.timeout
    if on_point and push_noise then
      start.push_noise = { direction = push_noise.direction, speed = push_noise.speed,
                           seed = rng:integer(0, 1 << 53) }
    end
    return start
  end

  local function state(obs) return M.state(obs, ref) end

  function features(obs)
    local rho, gamma, phi = state(obs)
    return { rho, gamma, phi }
  end

  -- Their failures: either 3 m to the side, the robot past the line first, the ball behind the
  -- start, the ball beside or behind the robot (|gamma| > 90 from its centre) or far off the
  -- target's line (|phi| > 150).
  local function failed(obs)
    local gamma, phi = M.centre_angles(obs)  -- the state's own on the point robot
    return math.abs(obs.robot.y) > 3 or math.abs(obs.ball.y) > 3 or obs.robot.x < M.line_x
        or obs.ball.x > x0 or math.abs(gamma) > 90 or math.abs(phi) > 150
  end

  -- GetReward.m: vx's reward is its speed where nothing is off and it walks near full speed,
  -- else the shortfall and how far off it is; vy's the alignment phi; vtheta's gamma and phi.
  -- The speed: the robot's progress towards the line over the step, or (options.requested_speed)
  -- the one the vx agent asked for (before the limits and the noise), as their Episode.m hands
  -- GetReward the requested Vr_req(1).
  function reward(obs, event)
    local rho, gamma, phi = state(obs)
    local th = M.th_max
    steps = steps + 1
    local speed = (last_x - obs.robot.x) * 1000 / step_time  -- [mm/s]
    last_x = obs.robot.x
    if options.requested_speed then speed = obs.requested.vx * 1000 end
    local over = { rho > th[1], math.abs(gamma) > th[2], math.abs(phi) > th[3] }
    if over[1] or over[2] or over[3] then faults = faults + 1 end
    if fr and failed(obs) then return { vx = fr, vy = fr, vtheta = fr } end
    local vmax = M.vx_max * 0.9
    local r = {}
    if over[1] or over[2] or over[3] or speed < vmax then
      -- GetReward.m writes sum(thres .* [ro abs(gama) abs(fi)] .*1/th_max), which MATLAB and
      -- Octave read as ((thres .* x) .* 1) / th_max, a least-squares division by the vector:
      -- sum(over x th) / sum(th^2) ("as_run"): rho's 250 mm outweighs the angles' 15 degrees (a
      -- gamma 20 degrees off costs vx 0.005, rho 300 mm 1.19). "per_threshold": sum(over x / th).
      local off, norm = 0, 0
      for k, v in ipairs({ rho, math.abs(gamma), math.abs(phi) }) do
        if over[k] then off = off + (per_threshold and v / th[k] or v * th[k]) end
        norm = norm + th[k] * th[k]
      end
      r.vx = -((1 - speed / vmax) + (per_threshold and off or off / norm))
    else
      r.vx = speed / vmax
    end
    local phi_band, gamma_band = M.angle_factor * th[3], M.angle_factor * th[2]
    r.vy = math.abs(phi) > phi_band and -1 or 1 + (1 - math.abs(phi) / phi_band)
    r.vtheta = (math.abs(gamma) > gamma_band or math.abs(phi) > phi_band) and -1
               or 1 + (1 - math.abs(gamma) / gamma_band) + (1 - math.abs(phi) / phi_band)
    return r
  end

  function terminal(obs, event)
    return obs.ball.x < M.line_x or failed(obs) or event.timeout or event.robot_off_field
  end

  metrics {
    score = { "fitness" },
    headline = { "fitness", "speed", "faults", "goal" },
    metric { name = "fitness" },
    metric { name = "speed", unit = "%" },
    metric { name = "faults", unit = "%" },
    metric { name = "goal", summary = "rate" },
    metric { name = "failed", summary = "rate" },
    metric { name = "time_to_line", unit = "s" },
  }

  -- Episode.m: speed is the robot's progress over the time (0 for a failed episode), faults the
  -- share of steps in the fault state, fitness (100 - speed + faults) / 2, lower is better.
  -- time_to_line: the world's time limit (200 s on the soccer field) where the ball did not
  -- reach it.
  function episode_metrics(obs, event)
    local failure = failed(obs)
    local crossed = obs.ball.x < M.line_x and not failure
    local speed_pct = 0
    if crossed and obs.time > 0 then speed_pct = (x0 - obs.robot.x) * 1000 / obs.time / M.vx_max * 100 end
    local faults_pct = steps > 0 and 100 * faults / steps or 0
    return {
      fitness = (100 - speed_pct + faults_pct) / 2,
      speed = speed_pct,
      faults = faults_pct,
      goal = crossed and math.abs(obs.ball.y) < 0.75,
      failed = failure,
      time_to_line = crossed and obs.time or time_limit,
    }
  end

  -- The pictures shade the fault state (evaluate --svg).
  function highlight(obs, event)
    local rho, gamma, phi = state(obs)
    return (rho > M.th_max[1] or math.abs(gamma) > M.th_max[2] or math.abs(phi) > M.th_max[3]) and "fault state"
  end

  -- A scripted dribbler (evaluate --oracle): keeps the dribbling foot on the ball-to-target line
  -- behind the ball, faces the target, walks at full speed while the ball is more than `near`
  -- ahead of the toe (the point `ref`) and at `touch_speed` through it (the best of a sweep from
  -- the authors' start: docs/results.md).
  local scripted = { near = 0.1, touch_speed = 60, lateral_gain = 2.0, turn_gain = 2.0 }

  local function from_world(obs)
    local r, b, t = obs.robot, obs.ball, obs.target
    local ux, uy = t.x - b.x, t.y - b.y
    local n = math.sqrt(ux * ux + uy * uy)
    ux, uy = ux / n, uy / n
    local px, py = r.x - b.x, r.y - b.y                     -- the robot from the ball
    local along = px * ux + py * uy                         -- < 0: behind the ball
    local across = -px * uy + py * ux + ref.left            -- the foot's distance left of the line
    local heading_error = kick.wrap(math.deg(math.atan(uy, ux) - r.theta))
    return {
      vx = along < -(scripted.near + ref.ahead) and M.vx_max or scripted.touch_speed,
      vy = -scripted.lateral_gain * across * 1000,
      vtheta = scripted.turn_gain * heading_error,
    }
  end

  -- The same rule from the state alone: the toe is rho sin(phi) left of that line and rho
  -- cos(phi) behind the ball, the target gamma + phi off the heading; "nodes": the state snapped
  -- to the table's nearest node first.
  local function node(v, g)
    local step = (g.max - g.min) / (g.cores - 1)
    return g.min + step * math.floor((math.max(g.min, math.min(g.max, v)) - g.min) / step + 0.5)
  end
  local function from_state(obs)
    local rho, gamma, phi = state(obs)
    if options.oracle == "nodes" then
      rho, gamma, phi = node(rho, M.grid.rho), node(gamma, M.grid.gamma), node(phi, M.grid.phi)
    end
    local behind, across = rho * math.cos(math.rad(phi)), rho * math.sin(math.rad(phi))  -- [mm]
    return {
      vx = behind > scripted.near * 1000 and M.vx_max or scripted.touch_speed,
      vy = -scripted.lateral_gain * across,
      vtheta = scripted.turn_gain * (gamma + phi),
    }
  end

  oracle = (options.oracle or "world") == "world" and from_world or from_state
end

return M
