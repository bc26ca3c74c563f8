// Episodes of the world: reset, step (one walk phase), the outcome of a kick, observations.
#include <algorithm>
#include <cmath>

#include "fsrl/error.h"
#include "world_impl.h"

namespace fsrl::sim {
namespace {

void require(bool ok, const std::string& what) {
  if (!ok) throw Error(what);
}

}  // namespace

Observation World::Impl::observe() const { return observe_at(ball_time()); }

Observation World::Impl::observe_at(double time) const {
  Observation o;
  const double t_phase = time - phase_start;
  o.robot = engine->body(std::min(t_phase, engine->params().half_step)).pose;
  o.left_foot = engine->foot(Foot::kLeft, t_phase).pose;
  o.right_foot = engine->foot(Foot::kRight, t_phase).pose;
  Vec3 c, v;
  ball_at(time, c, v);
  o.ball = {c[0], c[1], c[2]};
  o.ball_velocity = {v[0], v[1], v[2]};
  o.phase_type = engine->phase_type();
  o.phase_time = t_phase;
  o.time = time;
  o.target_x = start.target_x;
  o.target_y = start.target_y;
  return o;
}

void World::Impl::restart_at(double time) {
  Vec3 c, v, w;
  integrated_ball(c, v, w);
  if (ball_time() != time) v = w = Vec3(0);
  start_ball(time, c, v, w);
}

double World::Impl::ball_time() const { return ode ? ode->time() : integrator.getState().getTime(); }

void World::Impl::integrated_ball(Vec3& c, Vec3& v, Vec3& w) const {
  if (ode) {
    c = ode->centre();
    v = ode->velocity();
    w = ode->spin();
    return;
  }
  const SimTK::State& s = integrator.getState();
  c = ball.getBodyOriginLocation(s);
  v = ball.getBodyOriginVelocity(s);
  w = ball.getBodyAngularVelocity(s);
}

void World::Impl::start_ball(double time, const Vec3& c, const Vec3& v, const Vec3& w) {
  if (ode) {
    ode->restart(time, c, v, w);
    return;
  }
  SimTK::State& s = integrator.updAdvancedState();
  s.setTime(time);
  ball.setQToFitTranslation(s, c);
  ball.setUToFitVelocity(s, SimTK::SpatialVec(w, v));
  restart_simbody();
}

void World::Impl::advance_ball(double time) {
  if (ode) {
    ode->advance_to(time);
  } else {
    integrator.stepTo(time);
  }
}

// Restarts Simbody's integrator from its own advanced state as changed in place: the state the
// integrator would have copied, without copying it twice (a Simbody State's copy is about half
// a million instructions, several per episode).
void World::Impl::restart_simbody() {
  SimTK::State& s = integrator.updAdvancedState();
  system.realize(s, SimTK::Stage::Time);
  system.prescribe(s);
  integrator.initialize(s);  // copies nothing: a State assigned to itself stays as it is
}

World::World(const WorldParams& params) : params_(params) {
  params_.walk.validate();
  const BallParams& b = params_.ball;
  for (const double v :
       {b.radius, b.mass, b.inertia_factor, b.stiffness, b.stribeck_velocity, b.slip_regularisation,
        b.foot_slip_regularisation, params_.accuracy, params_.report_interval, params_.timeout}) {
    require(std::isfinite(v) && v > 0, "world parameter must be positive and finite");
  }
  impl_ = std::make_unique<Impl>(params_);
}

World::~World() = default;

Observation World::reset(const EpisodeStart& s) {
  for (const double v :
       {s.robot.x, s.robot.y, s.robot.theta, s.ball_x, s.ball_y, s.target_x, s.target_y}) {
    require(std::isfinite(v), "episode start must be finite");
  }
  require(!params_.field.off_carpet(s.robot.x, s.robot.y), "episode start: the robot must stand on the carpet");
  require(!params_.field.off_lines(s.ball_x, s.ball_y), "episode start: the ball must lie inside the field lines");
  {
    const WalkEngine standing(params_.walk, s.robot);
    const Vec3 ball(s.ball_x, s.ball_y, params_.ball.radius);
    for (const Foot foot : {Foot::kLeft, Foot::kRight}) {
      require(gap_to_foot(ball, standing.foot(foot, 0)) >= params_.ball.radius,
              "episode start: the ball must not lie under or inside a foot");
    }
  }
  Impl& w = *impl_;
  w.started = false;  // until the reset is complete
  w.engine.emplace(params_.walk, s.robot);
  w.forget_motions();
  w.start = s;
  w.phase_start = 0;
  w.touched = w.stepped_on = false;
  w.ignore_feet = false;
  w.ignore_phase_end = false;
  w.ball_asleep = true;
  w.clock = 0;
  w.glide.on = false;
  w.phase_length = params_.walk.half_step;
  if (!w.ode) {
    // The fresh state's time and the ball's variables on the integrator's own state, which the
    // first reset makes (nothing else in a State changes while the world runs; the robot's q
    // and u are prescribed at every restart).
    if (w.integrator.getAdvancedState().getNumSubsystems() == 0) w.integrator.initialize(w.fresh_state);
    SimTK::State& state = w.integrator.updAdvancedState();
    w.ball.setQFromVector(state, w.ball.getQAsVector(w.fresh_state));
    w.ball.setUFromVector(state, w.ball.getUAsVector(w.fresh_state));
  }
  w.start_ball(w.fresh_state.getTime(), Vec3(s.ball_x, s.ball_y, w.rest_height), Vec3(0), Vec3(0));
  w.started = true;
  return w.observe();
}

StepResult World::step(const WalkCommand& command) {
  Impl& w = *impl_;
  if (!w.started) throw UsageError("World::step before reset");
  StepResult r;
  r.command = w.engine->begin_phase(command);  // throws for a non-finite command, unchanged
  w.forget_motions();
  w.contact = false;
  w.phase_start = w.clock;
  const bool touched_before = w.touched;
  const double T = params_.walk.half_step;
  const double end = w.phase_start + T;
  // Fast path: a resting ball does not move until a foot can reach it; if none can this phase,
  // nothing is integrated, else integration starts where the feet first come within reach.
  double integrate_from = 0;
  if (params_.fast_path && (w.ball_asleep || w.glide.on)) {
    integrate_from = w.first_reach(0, T);
  }
  const bool skip = integrate_from < 0;
  if (!skip && w.glide.on) {
    w.end_glide(w.phase_start + integrate_from);  // a foot may meet it
  } else if (!skip) {
    // The prescribed velocities jump at a phase boundary: re-prescribe and restart the
    // integrator (also catching up with what was skipped).
    w.restart_at(w.phase_start + integrate_from);
  }
  auto check_field = [&](const Observation& o) {
    r.events.robot_off_field = r.events.robot_off_field || params_.field.off_carpet(o.robot.x, o.robot.y);
    r.events.ball_off_field = r.events.ball_off_field || params_.field.off_lines(o.ball.x, o.ball.y);
  };
  Vec3d ball_before;  // where the ball was at the last report
  {
    Vec3 c, unused;
    w.ball_at(w.phase_start, c, unused);
    ball_before = {c[0], c[1], c[2]};
  }
  for (double t = w.phase_start; t < end - 1e-12;) {
    t = std::min(end, t + params_.report_interval);
    if (skip || w.glide.on || t <= w.phase_start + integrate_from) {
      // Nothing is integrated: the ball rests or glides analytically. Events at the phase end.
      if (w.trace) w.trace(w.observe_at(t));
      continue;
    }
    w.advance_ball(t);
    const Observation o = w.observe();
    if (w.trace) w.trace(o);
    check_field(o);
    if (w.touched && !touched_before && !r.events.touched) {
      r.events.touched = true;
      w.touch_position = ball_before;  // the resting ball, just before the foot met it
    }
    if (w.touched) {
      const double speed = std::hypot(o.ball_velocity.x, o.ball_velocity.y);
      r.events.ball_at_rest = speed < params_.rest_speed && o.time > w.touch_time + 0.05;
      if (params_.fast_path && w.try_start_glide(params_.ball)) continue;
    }
    ball_before = o.ball;
  }
  w.clock = end;
  r.observation = w.observe_at(w.clock);
  if (skip || w.glide.on) {
    const Observation& o = r.observation;
    check_field(o);
    if (w.touched) {
      r.events.ball_at_rest = std::hypot(o.ball_velocity.x, o.ball_velocity.y) < params_.rest_speed;
    }
  }
  if (w.touched) w.ball_asleep = false;
  if (r.events.touched) {
    r.events.touch_foot = w.touch_foot;
    r.events.touch_time = w.touch_time;
  }
  r.events.contact = w.contact;
  if (w.contact) {
    r.events.contact_foot = w.contact_foot;
    r.events.contact_time = w.contact_time;
  }
  r.events.stepped_on_ball = w.stepped_on;
  r.events.timeout = r.observation.time >= params_.timeout;
  return r;
}

RobotFrames World::robot_frames() const {
  if (!impl_->started) throw UsageError("World::robot_frames before reset");
  return robot_frames(impl_->clock);
}

RobotFrames World::robot_frames(double time) const {
  const Impl& w = *impl_;
  if (!w.started) throw UsageError("World::robot_frames before reset");
  // The whole biped's bodies, whichever system is integrated (the ball is not looked at).
  const SimTK::MultibodySystem& biped = w.biped.system;
  SimTK::State& s = w.frames_state;
  s.setTime(time);
  biped.realize(s, SimTK::Stage::Time);
  biped.prescribe(s);
  biped.realize(s, SimTK::Stage::Position);
  auto frame = [&](int body) {
    const SimTK::Transform& X = w.biped.robot[body].getBodyTransform(s);
    BodyFrame f;
    f.origin = {X.p()[0], X.p()[1], X.p()[2]};
    const SimTK::Mat33& R = X.R().asMat33();
    for (int i = 0; i < 9; ++i) f.rotation[i] = R(i / 3, i % 3);
    return f;
  };
  return {frame(kTorso),     frame(kLeftFoot),   frame(kRightFoot), frame(kLeftThigh),
          frame(kLeftTibia), frame(kRightThigh), frame(kRightTibia)};
}

void World::set_trace(std::function<void(const Observation&)> trace) {
  impl_->trace = std::move(trace);
}

Outcome World::outcome(double max_time) {
  Impl& w = *impl_;
  if (!w.started || !w.touched) throw UsageError("World::outcome without a touch");
  Outcome out;
  out.touch_position = w.touch_position;
  // The robot holds its last pose (the phase clock runs past the phase: it stays still).
  w.ignore_phase_end = true;
  w.forget_motions();
  const BallParams& b = params_.ball;
  auto rest_at = [&](const Vec3& c) {
    out.rest_position = {c[0], c[1], c[2]};
    const double dx = c[0] - out.touch_position.x, dy = c[1] - out.touch_position.y;
    out.distance = std::hypot(dx, dy);
    out.direction = std::atan2(dy, dx);
    return out;
  };
  // The analytic glide to rest from time `from`, traced every 20 ms as the integrated roll is.
  auto analytic_rest = [&](double from) {
    const Impl::Glide& g = w.glide;
    const double to_rest = g.motion->time_to_speed(params_.rest_speed);
    if (w.trace) {
      const double stop = g.t0 + to_rest;
      for (double t = from + 0.02; t < stop; t += 0.02) w.trace(w.observe_at(t));
      w.trace(w.observe_at(stop));
    }
    return rest_at(g.p0 + g.dir * g.motion->at(to_rest).distance);
  };
  // Fast path: a gliding ball that can never reach the resting feet again stops where the
  // analytic glide says. (In the phase clock, the feet rest at the end of the last phase.)
  auto path_clear = [&] {
    const double stop = w.glide.t0 + w.glide.motion->stop_time() - w.phase_start;
    return w.first_reach(w.clock - w.phase_start, std::max(stop, w.clock - w.phase_start)) < 0;
  };
  if (params_.fast_path && w.glide.on) {
    if (path_clear()) return analytic_rest(w.clock);
    w.end_glide(w.clock);
  } else {
    w.restart_at(w.clock);  // the robot stopped: prescribe it so
  }
  const double until = w.ball_time() + max_time;
  Vec3 c, v, spin;
  for (double t = w.ball_time(); t < until;) {
    t = std::min(until, t + 0.02);
    w.advance_ball(t);
    if (w.trace) w.trace(w.observe());
    w.integrated_ball(c, v, spin);
    if (std::hypot(v[0], v[1]) < params_.rest_speed) break;
    if (params_.fast_path && w.try_start_glide(b) && path_clear()) return analytic_rest(t);
    w.glide.on = false;
  }
  w.integrated_ball(c, v, spin);
  return rest_at(c);
}

}  // namespace fsrl::sim
