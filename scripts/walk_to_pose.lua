-- A behaviour in one file, no C++ (it borrows one helper, the angle wrap, from the kick's
-- module): walk to a pose behind the ball, facing the goal, without touching the ball (the
-- set-up a kick or a dribble starts from). The tutorial of
-- docs/scenario-api.md ("A new behaviour in one file") walks through it.
--
-- The pose: on the line from the target through the ball, `behind` metres beyond the ball,
-- heading at the target. State: the pose's distance and bearing from the robot, the robot's
-- heading error, the gait phase. Three agents (vx, vy, vtheta) share one reward. Units: the
-- world speaks metres and radians; the state speaks millimetres and degrees.

local behind = 0.30                   -- m from the ball's centre to the robot's at the pose
local reach, aim = 0.10, 15           -- m, deg: the pose counts as reached within these
local time_limit = 40                 -- s of simulated time per episode
local d_max, bearing_max, heading_max = 1500, 180, 90  -- mm, deg, deg: the state's ranges
local deg = 180 / math.pi
local wrap = (import "inwalk_kick_common").wrap  -- an angle to (-180, 180] degrees

scenario {
  name = "walk_to_pose",
  environment = "inwalk_kick",
  decision = "half_step",
  summary = string.format("pose %g m behind the ball, within %g m and %g deg", behind, reach, aim),
}
basis { kernel = "gaussian3sigma", sigma = 0.5, width = 3 }
learning { alpha = 0.1, gamma = 0.99, lambda = 0.9, decay = 15, episodes = 1000 }

state {
  continuous { name = "distance", unit = "mm",  min = 0,    max = d_max,       cores = 13 },
  continuous { name = "bearing",  unit = "deg", min = -bearing_max, max = bearing_max, cores = 13 },
  continuous { name = "heading",  unit = "deg", min = -heading_max, max = heading_max, cores = 11 },
  discrete   { name = "phaseType", values = 2 },
}

agents {
  decomposition = "decentralized",
  agent { name = "vx",     unit = "mm/s",  min = -40, max = 120, count = 17 },
  agent { name = "vy",     unit = "mm/s",  min = -70, max = 70,  count = 15 },
  agent { name = "vtheta", unit = "deg/s", min = -30, max = 30,  count = 13 },
}

-- The pose's distance [mm] and bearing [deg] from the robot, and the robot's heading error
-- [deg] against facing the target.
local function pose_errors(obs)
  local b, t, r = obs.ball, obs.target, obs.robot
  local ux, uy = b.x - t.x, b.y - t.y
  local n = math.sqrt(ux * ux + uy * uy)
  ux, uy = ux / n, uy / n
  local px, py = b.x + behind * ux, b.y + behind * uy  -- the pose, beyond the ball from the target
  local dx, dy = px - r.x, py - r.y
  local distance = math.sqrt(dx * dx + dy * dy) * 1000
  local bearing = wrap(math.atan(dy, dx) * deg - r.theta * deg)
  local heading = wrap(math.atan(-uy, -ux) * deg - r.theta * deg)
  return distance, bearing, heading
end

local last  -- the shaping potential after the previous step (reward)

local function reached(obs)
  local distance, _, heading = pose_errors(obs)
  return distance < reach * 1000 and math.abs(heading) < aim
end

-- Starts: the ball 1.5 m from the goal centre; the robot 0.8 to 1.6 m from the ball, on either
-- side, anywhere but between the ball and the goal, heading within 60 deg of the ball.
function reset(rng, world)
  last = nil
  local ball, target = { x = 1.5, y = 0.0 }, { x = 0.0, y = 0.0 }
  local side = rng:uniform(-150, 150) / deg          -- from the ball, 0: straight behind it
  local r = rng:uniform(0.8, 1.6)
  local x, y = ball.x + r * math.cos(side), ball.y + r * math.sin(side)
  local theta = math.atan(ball.y - y, ball.x - x) + rng:uniform(-60, 60) / deg
  return { robot = { x = x, y = y, theta = theta }, ball = ball, target = target }
end

function features(obs)
  local distance, bearing, heading = pose_errors(obs)
  return { distance, bearing, heading, obs.phase_type }
end

-- Per step: a small cost of time, plus the progress made towards the pose (the drop of a
-- potential, the way still to go: potential-based shaping, which leaves the best policy as it
-- is); reaching the pose pays 10, touching the ball costs 10.
local function potential(obs)
  local distance, _, heading = pose_errors(obs)
  return distance / 1000 + 0.5 * math.abs(heading) / heading_max
end

function reward(obs, event)
  if event.touched then return -10 end
  if reached(obs) then return 10 end
  local now = potential(obs)
  local r = -0.05 + 5 * ((last or now) - now)
  last = now
  return r
end

function terminal(obs, event)
  return reached(obs) or event.touched or obs.time > time_limit or event.timeout
      or event.robot_off_field or event.ball_off_field or event.stepped_on_ball
end

-- What an episode achieved, in this file's own terms (docs/scenario-api.md, "Metrics the
-- scenario reports"): reached the pose (a rate), how long it took, how far off it ended.
metrics {
  success = "reached",
  score = { "time_to_pose" },
  headline = { "reached", "time_to_pose", "pose_error", "heading_error" },
  metric { name = "reached", summary = "rate" },
  metric { name = "time_to_pose", unit = "s" },
  metric { name = "pose_error", unit = "m" },
  metric { name = "heading_error", unit = "deg" },
}

function episode_metrics(obs, event)
  local distance, _, heading = pose_errors(obs)
  local ok = reached(obs) and not event.touched
  return {
    reached = ok,
    time_to_pose = ok and obs.time or time_limit,  -- a miss counts as the whole time limit
    pose_error = distance / 1000,
    heading_error = math.abs(heading),
  }
end
