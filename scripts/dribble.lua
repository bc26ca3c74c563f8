-- Ball-dribbling, the authors' D-RL setting (repository dleottau/Thesis-DRL, Dribbling/ at
-- revision e52059d: RUN_SCRIPT.m, Episode.m, GetReward.m, mov.c) on the soccer_field world: push
-- the ball 6 m to the line and between the posts, fast and without losing it. A first version,
-- which does not learn yet (issue 36, open): what it takes from their code, where it differs
-- and what was measured is in docs/scenario-api.md ("Ball-dribbling, work in progress").
--
-- Their state: rho (distance to the ball, mm), gamma (the ball's bearing, deg) and phi (the
-- robot-ball-target alignment, deg) on a 13 x 9 x 9 grid of nearest nodes (the box kernel);
-- 17 actions per agent; one reward per agent (GetReward.m); softmax with a decaying temperature
-- (their DRL run "MA1": alpha 0.2, lambda 0.8, softmax 11, decay 7).
local kick = import "inwalk_kick_common"  -- its geometry(x, y, theta, ball, target)

local line_x = 0.0          -- the goal line; the robot starts 6 m from it (their maxDistance)
local start_x = 6.0
local toe = 0.10            -- m ahead of the robot's centre: where rho is measured from
local foot_y = -0.05        -- m left of the centre: the dribbling foot (the right one)
local th_max = { 250, 15, 15 }  -- mm, deg, deg: beyond any, the "fault state"
local vx_max = 100          -- mm/s: their Vr_max(1); speed % is of this
local angle_factor = 0.3    -- GetReward.m

scenario {
  name = "dribble",
  environment = "soccer_field",
  decision = "half_step",
  summary = "D-RL over a 13 x 9 x 9 table, softmax 11 (decay 7), alpha 0.2, lambda 0.8",
}
basis { kernel = "box" }
-- Episode.m updates before it tests for the end: the last step bootstraps from the state reached,
-- a failure included (without it, ending early is what agents earning -1 a step learn).
learning {
  alpha = 0.2, gamma = 0.99, lambda = 0.8, selection = "softmax", temperature = 11,
  decay = math.log(20) * 7, episodes = 2000, bootstrap_at_terminal = true, bootstrap_at_cap = true,
}

state {
  continuous { name = "rho",   unit = "mm",  min = 0,   max = 600, cores = 13 },
  continuous { name = "gamma", unit = "deg", min = -40, max = 40,  cores = 9 },
  continuous { name = "phi",   unit = "deg", min = -40, max = 40,  cores = 9 },
}

agents {
  decomposition = "decentralized",
  agent { name = "vx",     unit = "mm/s",  min = 0,   max = 100, count = 17 },
  agent { name = "vy",     unit = "mm/s",  min = -40, max = 40,  count = 17 },
  agent { name = "vtheta", unit = "deg/s", min = -40, max = 40,  count = 17 },
}

-- rho, gamma, phi from the dribbling foot's toe.
local function dribble_state(obs)
  local r = obs.robot
  local c, s = math.cos(r.theta), math.sin(r.theta)
  local x, y = r.x + toe * c - foot_y * s, r.y + toe * s + foot_y * c
  return kick.geometry(x, y, r.theta, obs.ball, obs.target)
end

-- Per episode: the steps, those in the fault state, the robot's forward speed over the last step.
local steps, faults, last_x, speed, half_step = 0, 0, start_x, 0, 0.2625

function reset(rng, world)
  steps, faults, last_x, speed, half_step = 0, 0, start_x, 0, world.half_step
  -- Their start: the ball 0.99 x 250 mm in front of the robot (here of the dribbling foot's
  -- toe, rho 247.5 mm, gamma 0), the target 2 m past the line.
  return {
    robot = { x = start_x, y = 0.0, theta = math.pi },
    ball = { x = start_x - toe - 0.2475, y = foot_y * math.cos(math.pi) },
    target = { x = line_x - 2.0, y = 0.0 },
  }
end

function features(obs)
  local rho, gamma, phi = dribble_state(obs)
  return { rho, gamma, phi }
end

-- GetReward.m: vx's reward is its speed where nothing is off and it walks near full speed, else
-- the shortfall and how far off it is; vy's the alignment phi; vtheta's gamma and phi.
function reward(obs, event)
  local rho, gamma, phi = dribble_state(obs)
  steps = steps + 1
  speed = (last_x - obs.robot.x) * 1000 / half_step  -- forward, towards the line [mm/s]
  last_x = obs.robot.x
  local over = { rho > th_max[1], math.abs(gamma) > th_max[2], math.abs(phi) > th_max[3] }
  if over[1] or over[2] or over[3] then faults = faults + 1 end
  local vmax = vx_max * 0.9
  local r = {}
  if over[1] or over[2] or over[3] or speed < vmax then
    local off = 0
    for k, v in ipairs({ rho, math.abs(gamma), math.abs(phi) }) do
      if over[k] then off = off + v / th_max[k] end
    end
    r.vx = -((1 - speed / vmax) + off)
  else
    r.vx = speed / vmax
  end
  local phi_band, gamma_band = angle_factor * th_max[3], angle_factor * th_max[2]
  r.vy = math.abs(phi) > phi_band and -1 or 1 + (1 - math.abs(phi) / phi_band)
  r.vtheta = (math.abs(gamma) > gamma_band or math.abs(phi) > phi_band) and -1
             or 1 + (1 - math.abs(gamma) / gamma_band) + (1 - math.abs(phi) / phi_band)
  return r
end

local function failed(obs, gamma, phi)
  return math.abs(obs.robot.y) > 3 or math.abs(obs.ball.y) > 3 or obs.robot.x < line_x
      or obs.ball.x > start_x or math.abs(gamma) > 90 or math.abs(phi) > 150
end

function terminal(obs, event)
  local _, gamma, phi = dribble_state(obs)
  return obs.ball.x < line_x or failed(obs, gamma, phi) or event.timeout or event.robot_off_field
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
function episode_metrics(obs, event)
  local _, gamma, phi = dribble_state(obs)
  local crossed = obs.ball.x < line_x and not failed(obs, gamma, phi)
  local speed_pct = 0
  if crossed and obs.time > 0 then speed_pct = (start_x - obs.robot.x) * 1000 / obs.time / vx_max * 100 end
  local faults_pct = steps > 0 and 100 * faults / steps or 0
  return {
    fitness = (100 - speed_pct + faults_pct) / 2,
    speed = speed_pct,
    faults = faults_pct,
    goal = crossed and math.abs(obs.ball.y) < 0.75,
    failed = failed(obs, gamma, phi),
    time_to_line = crossed and obs.time or 200,
  }
end

-- A scripted dribbler (evaluate --oracle): keeps the dribbling foot (the right one, 5 cm right
-- of the robot's centre) on the ball-to-target line behind the ball, faces the target, walks at
-- full speed while the ball is far ahead and at `touch_speed` through it.
local scripted = { near = 0.2, touch_speed = 60, lateral_gain = 2.0, turn_gain = 2.0 }

function oracle(obs, event)
  local r, b, t = obs.robot, obs.ball, obs.target
  local ux, uy = t.x - b.x, t.y - b.y
  local n = math.sqrt(ux * ux + uy * uy)
  ux, uy = ux / n, uy / n
  local px, py = r.x - b.x, r.y - b.y                     -- the robot from the ball
  local along = px * ux + py * uy                         -- < 0: behind the ball
  local across = -px * uy + py * ux + foot_y              -- the foot's distance left of the line
  local heading_error = kick.wrap((math.atan(uy, ux) - r.theta) * 180 / math.pi)
  return {
    vx = along < -scripted.near and vx_max or scripted.touch_speed,
    vy = -scripted.lateral_gain * across * 1000,
    vtheta = scripted.turn_gain * heading_error,
  }
end

