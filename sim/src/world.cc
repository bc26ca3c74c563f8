#include "fsrl/sim/world.h"

#include <Simbody.h>

#include <algorithm>
#include <cmath>
#include <optional>

namespace fsrl::sim {
namespace {

using SimTK::Real;
using SimTK::Vec3;

constexpr double kTorsoHeight = 0.35;  // torso origin above the ground; the torso has no contact
const Vec3 kFootHalf(0.075, 0.0375, 0.015);  // NAO foot collision box 150 x 75 x 30 mm

void require(bool ok, const std::string& what) {
  if (!ok) throw std::invalid_argument(what);
}

// Distance from a point (the ball's centre) to a foot's collision box, from the walk engine's
// pose of that foot (sole centre, height and yaw).
double gap_to_foot(const Vec3& c, const FootState& f) {
  const double dx = c[0] - f.pose.x, dy = c[1] - f.pose.y;
  const double cs = std::cos(f.pose.theta), sn = std::sin(f.pose.theta);
  const Vec3 local(cs * dx + sn * dy, -sn * dx + cs * dy, c[2] - (f.z + kFootHalf[2]));
  Vec3 gap;
  for (int i = 0; i < 3; ++i) gap[i] = local[i] - std::clamp(local[i], -kFootHalf[i], kFootHalf[i]);
  return gap.norm();
}

// Added to the ball's radius when deciding whether a foot can reach it: covers the foot's
// travel between two samples of its path (at most 4 mm) and the ball's sag.
constexpr double kReachMargin = 0.01;

}  // namespace

struct World::Impl {
  // What the prescribed motions and the contact force read; owned here, read by Simbody.
  std::optional<WalkEngine> engine;
  double phase_start = 0;
  // Touch bookkeeping written by the contact force (mutable: forces are const in Simbody).
  mutable bool touched = false, stepped_on = false;
  mutable double touch_time = 0;
  mutable Foot touch_foot = Foot::kLeft;
  bool ignore_feet = false;
  bool ignore_phase_end = false;  // outcome(): the feet rest after the last phase
  Vec3d touch_position;

  SimTK::MultibodySystem system;
  SimTK::SimbodyMatterSubsystem matter{system};
  SimTK::GeneralForceSubsystem forces{system};
  SimTK::MobilizedBody::Free ball;
  SimTK::MobilizedBody::Bushing torso, left, right;
  std::unique_ptr<SimTK::RungeKuttaMersonIntegrator> integrator;
  SimTK::State state;  // scratch for resets; the live state is integrator->getState()
  bool started = false;
  bool ball_asleep = true;  // resting since the reset, never touched
  // Simulated time. While phases are skipped the integrator's state stays behind; it is moved
  // to `clock` only when a phase needs integrating again.
  double clock = 0;
  EpisodeStart start;
  std::function<void(const Observation&)> trace;
  double phase_length = 0;  // the walk's half-step

  explicit Impl(const WorldParams& p);
  FootState prescribed(int which, double t) const;
  Observation observe() const;
  // The robot at `time` (analytic), the ball as the integrator's state has it.
  Observation observe_at(double time) const;
  // Fast path, after a touch: the ball rolls without slip along a line, clear of the feet, so
  // only rolling resistance acts and its motion is analytic.
  struct Roll {
    bool on = false;
    double t0 = 0, v0 = 0, decel = 0;
    Vec3 p0, dir;
  };
  Roll roll;
  // Ball centre and velocity at `time`: analytic while rolling, else the integrator's state.
  void ball_at(double time, Vec3& position, Vec3& velocity) const;
  // The earliest time into the current phase, from `from` on (a sample of the analytic foot and
  // ball paths, one sample early), at which a foot can reach the ball; negative if none can.
  double first_reach(double half_step, double radius, double from = 0) const;
  // If the integrated ball now rolls without slip on the carpet and no foot can reach it for
  // the rest of the phase, switches to the analytic roll and returns true.
  bool try_start_roll(const BallParams& b);
  // Puts the analytic ball into Simbody at `time` (rolling without slip) and restarts there.
  void end_roll(double time, double radius);
  void restart_at(double time);
};

namespace {

// Prescribes a Bushing (q = rotations x, y, z, then translations x, y, z in the ground frame)
// from the walk engine: 0 the torso, 1 the left foot, 2 the right foot.
class WalkMotion : public SimTK::Motion::Custom::Implementation {
 public:
  WalkMotion(const World::Impl* world, int which) : world_(world), which_(which) {}
  Implementation* clone() const override { return new WalkMotion(*this); }
  SimTK::Motion::Level getLevel(const SimTK::State&) const override {
    return SimTK::Motion::Position;
  }
  void calcPrescribedPosition(const SimTK::State& s, int nq, Real* q) const override {
    const FootState f = at(s);
    fill(nq, q, {0, 0, f.pose.theta, f.pose.x, f.pose.y, f.z + height()});
  }
  void calcPrescribedPositionDot(const SimTK::State& s, int nq, Real* qd) const override {
    const FootState f = at(s);
    fill(nq, qd, {0, 0, f.velocity.omega, f.velocity.vx, f.velocity.vy, f.vz});
  }
  void calcPrescribedPositionDotDot(const SimTK::State& s, int nq, Real* qdd) const override {
    const FootState f = at(s);
    fill(nq, qdd, {0, 0, f.acceleration.omega, f.acceleration.vx, f.acceleration.vy, f.az});
  }

 private:
  FootState at(const SimTK::State& s) const {
    return world_->prescribed(which_, s.getTime() - world_->phase_start);
  }
  double height() const { return which_ == 0 ? kTorsoHeight : kFootHalf[2]; }
  static void fill(int nq, Real* out, std::initializer_list<double> v) {
    int i = 0;
    for (double x : v) {
      if (i < nq) out[i++] = x;
    }
  }
  const World::Impl* world_;
  int which_;
};

// All contacts of the ball: the carpet (a plane at z = 0) and the two foot boxes. Hunt-Crossley
// normal force k d^1.5 (1 + 1.5 c d'), regularised Stribeck friction, and on the carpet a
// rolling-resistance torque.
class BallContact : public SimTK::Force::Custom::Implementation {
 public:
  BallContact(const World::Impl* world, const BallParams& p) : world_(world), p_(p) {}

  void calcForce(const SimTK::State& s, SimTK::Vector_<SimTK::SpatialVec>& body_forces,
                 SimTK::Vector_<Vec3>&, SimTK::Vector&) const override {
    const Vec3 c = world_->ball.getBodyOriginLocation(s);
    const SimTK::SpatialVec V = world_->ball.getBodyVelocity(s);
    const Vec3 w = V[0], v = V[1];
    Vec3 force(0), torque(0);
    // Carpet.
    const double d_ground = p_.radius - c[2];
    if (d_ground > 0) {
      const Vec3 n(0, 0, 1);
      contact(n, d_ground, v + w % (-p_.radius * n), Vec3(0), p_.ground_dissipation,
              p_.ground_friction_static, p_.ground_friction_dynamic, force, torque, w, true);
    }
    if (!world_->ignore_feet) {
      foot(s, world_->left, Foot::kLeft, c, v, w, force, torque);
      foot(s, world_->right, Foot::kRight, c, v, w, force, torque);
    }
    world_->ball.applyBodyForce(s, SimTK::SpatialVec(torque, force), body_forces);
  }

  Real calcPotentialEnergy(const SimTK::State&) const override { return 0; }

 private:
  void foot(const SimTK::State& s, const SimTK::MobilizedBody& body, Foot which, const Vec3& c,
            const Vec3& v, const Vec3& w, Vec3& force, Vec3& torque) const {
    const SimTK::Transform& X = body.getBodyTransform(s);
    const Vec3 local = ~X * c;  // ball centre in the foot frame (origin: box centre)
    Vec3 closest;
    for (int i = 0; i < 3; ++i) closest[i] = std::clamp(local[i], -kFootHalf[i], kFootHalf[i]);
    const Vec3 d = local - closest;
    const double dist = d.norm();
    if (dist >= p_.radius) return;
    // Centre inside the box (a foot came down on the ball): push it out along the box's z.
    const Vec3 n_local = dist > 1e-9 ? d / dist : Vec3(0, 0, -1);
    const Vec3 n = X.R() * n_local;
    const double depth = p_.radius - dist;
    const Vec3 foot_point_velocity = body.findStationVelocityInGround(s, closest);
    contact(n, depth, v + w % (-p_.radius * n), foot_point_velocity, p_.foot_dissipation,
            p_.foot_friction, p_.foot_friction, force, torque, w, false);
    if (s.getTime() > world_->phase_start + world_->engine->params().half_step + 1e-9 &&
        !world_->ignore_phase_end) {
      return;  // not this phase (only a trial state can get here)
    }
    if (!world_->touched || s.getTime() < world_->touch_time) {
      world_->touched = true;
      world_->touch_time = s.getTime();
      world_->touch_foot = which;
    }
    if (n[2] < -0.5) world_->stepped_on = true;
  }

  void contact(const Vec3& n, double depth, const Vec3& ball_point_velocity,
               const Vec3& other_velocity, double dissipation, double mu_static,
               double mu_dynamic, Vec3& force, Vec3& torque, const Vec3& w, bool rolling) const {
    const Vec3 vrel = ball_point_velocity - other_velocity;
    const double vn = ~vrel * n;
    const double fn = std::max(0.0, p_.stiffness * std::pow(depth, 1.5) * (1.0 - 1.5 * dissipation * vn));
    if (fn <= 0) return;
    const Vec3 vt = vrel - vn * n;
    const double slip = vt.norm();
    const double u = slip / p_.stribeck_velocity;
    const double mu = mu_dynamic + (mu_static - mu_dynamic) * std::exp(-u * u);
    const Vec3 ft = -mu * fn * vt / std::sqrt(slip * slip + p_.slip_regularisation * p_.slip_regularisation);
    const Vec3 r = -p_.radius * n;  // centre to contact point
    force += fn * n + ft;
    torque += r % ft;
    if (rolling) {
      const Vec3 wh = w - (~w * n) * n;
      const double wn = wh.norm();
      const double reg = p_.slip_regularisation / p_.radius;
      torque += -p_.rolling_resistance * p_.radius * fn * wh / std::sqrt(wn * wn + reg * reg);
    }
  }

  const World::Impl* world_;
  BallParams p_;
};

}  // namespace

World::Impl::Impl(const WorldParams& p) {
  const BallParams& b = p.ball;
  SimTK::Body::Rigid ball_body(SimTK::MassProperties(
      b.mass, Vec3(0), SimTK::UnitInertia(b.inertia_factor * b.radius * b.radius)));
  ball = SimTK::MobilizedBody::Free(matter.Ground(), SimTK::Transform(), ball_body, SimTK::Transform());
  // The robot is kinematic: its masses do not matter to the ball; NAO values for completeness.
  SimTK::Body::Rigid torso_body(SimTK::MassProperties(1.05, Vec3(0), SimTK::UnitInertia(0.01)));
  SimTK::Body::Rigid foot_body(SimTK::MassProperties(0.172, Vec3(0), SimTK::UnitInertia(0.001)));
  torso = SimTK::MobilizedBody::Bushing(matter.Ground(), SimTK::Transform(), torso_body, SimTK::Transform());
  left = SimTK::MobilizedBody::Bushing(matter.Ground(), SimTK::Transform(), foot_body, SimTK::Transform());
  right = SimTK::MobilizedBody::Bushing(matter.Ground(), SimTK::Transform(), foot_body, SimTK::Transform());
  SimTK::Motion::Custom(torso, new WalkMotion(this, 0));
  SimTK::Motion::Custom(left, new WalkMotion(this, 1));
  SimTK::Motion::Custom(right, new WalkMotion(this, 2));
  SimTK::Force::Gravity(forces, matter, -SimTK::ZAxis, 9.81);
  SimTK::Force::Custom(forces, new BallContact(this, b));
  system.realizeTopology();
}

FootState World::Impl::prescribed(int which, double t) const {
  if (!engine) return {};
  if (which == 0) return engine->body(std::min(t, engine->params().half_step));
  const FootState f = engine->foot(which == 1 ? Foot::kLeft : Foot::kRight, t);
  return f;
}

Observation World::Impl::observe() const { return observe_at(integrator->getState().getTime()); }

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

// When a foot box first comes within reach of the ball during the current phase, from the walk
// engine's analytic trajectory sampled 32 times; the margin covers the foot's travel between
// samples (at most 4 mm) and the ball's sag.
void World::Impl::ball_at(double time, Vec3& position, Vec3& velocity) const {
  if (!roll.on) {
    position = ball.getBodyOriginLocation(integrator->getState());
    velocity = ball.getBodyOriginVelocity(integrator->getState());
    return;
  }
  const double tau = std::max(0.0, time - roll.t0);
  const double stop = roll.v0 / roll.decel;
  const double tc = std::min(tau, stop);
  position = roll.p0 + roll.dir * (roll.v0 * tc - 0.5 * roll.decel * tc * tc);
  velocity = roll.dir * std::max(0.0, roll.v0 - roll.decel * tau);
}

double World::Impl::first_reach(double half_step, double radius, double from) const {
  constexpr int kSamples = 32;
  for (int k = 0; k <= kSamples; ++k) {
    const double t = from + (half_step - from) * k / kSamples;
    Vec3 c, unused;
    ball_at(phase_start + t, c, unused);
    for (const Foot foot : {Foot::kLeft, Foot::kRight}) {
      if (gap_to_foot(c, engine->foot(foot, t)) < radius + kReachMargin) {
        return from + (half_step - from) * std::max(0, k - 1) / kSamples;
      }
    }
  }
  return -1.0;
}

bool World::Impl::try_start_roll(const BallParams& b) {
  const SimTK::State& now = integrator->getState();
  const Vec3 c = ball.getBodyOriginLocation(now);
  const Vec3 v = ball.getBodyOriginVelocity(now);
  const Vec3 om = ball.getBodyAngularVelocity(now);
  const double speed = std::hypot(v[0], v[1]);
  const Vec3 slip = v + om % Vec3(0, 0, -b.radius);
  if (!(c[2] < b.radius && std::abs(v[2]) < 0.01 && slip.norm() < 0.001 && speed > 0)) return false;
  roll = {true, now.getTime(), speed, b.rolling_resistance * 9.81 / (1.0 + b.inertia_factor), c,
          Vec3(v[0] / speed, v[1] / speed, 0)};
  // Clear of the feet for the rest of this phase (the feet hold still after the last one)?
  if (first_reach(phase_length, b.radius, std::min(phase_length, now.getTime() - phase_start)) >= 0) {
    roll.on = false;
  }
  return roll.on;
}

void World::Impl::end_roll(double time, double radius) {
  Vec3 c, v;
  ball_at(time, c, v);
  roll.on = false;
  SimTK::State s = integrator->getState();
  s.setTime(time);
  ball.setQToFitTranslation(s, c);
  // Rolling without slip: v + w x (-r z) = 0.
  ball.setUToFitVelocity(s, SimTK::SpatialVec(Vec3(-v[1] / radius, v[0] / radius, 0), v));
  system.realize(s, SimTK::Stage::Time);
  system.prescribe(s);
  integrator->initialize(s);
}

// Puts the live state at `time` with the prescribed motion of the current phase and restarts the
// integrator there. A ball that was left asleep is put at rest exactly.
void World::Impl::restart_at(double time) {
  SimTK::State s = integrator->getState();
  if (s.getTime() != time) {
    s.setTime(time);
    ball.setUToFitVelocity(s, SimTK::SpatialVec(Vec3(0), Vec3(0)));
  }
  system.realize(s, SimTK::Stage::Time);
  system.prescribe(s);
  integrator->initialize(s);
}

World::World(const WorldParams& params) : params_(params) {
  params_.walk.validate();
  const BallParams& b = params_.ball;
  for (const double v : {b.radius, b.mass, b.inertia_factor, b.stiffness, b.stribeck_velocity,
                         b.slip_regularisation, params_.accuracy, params_.report_interval,
                         params_.timeout}) {
    require(std::isfinite(v) && v > 0, "world parameter must be positive and finite");
  }
  impl_ = std::make_unique<Impl>(params_);
}

World::~World() = default;

Observation World::reset(const EpisodeStart& s) {
  for (const double v : {s.robot.x, s.robot.y, s.robot.theta, s.ball_x, s.ball_y, s.target_x, s.target_y}) {
    require(std::isfinite(v), "episode start must be finite");
  }
  // The field's frame: the target goal line at x = 0, the field towards +x.
  const double cx = params_.field.length / 2;
  require(std::abs(s.robot.x - cx) <= params_.field.carpet_length / 2 &&
              std::abs(s.robot.y) <= params_.field.carpet_width / 2,
          "episode start: the robot must stand on the carpet");
  require(std::abs(s.ball_x - cx) <= params_.field.length / 2 &&
              std::abs(s.ball_y) <= params_.field.width / 2,
          "episode start: the ball must lie inside the field lines");
  {
    const WalkEngine standing(params_.walk, s.robot);
    const Vec3 ball(s.ball_x, s.ball_y, params_.ball.radius);
    for (const Foot foot : {Foot::kLeft, Foot::kRight}) {
      require(gap_to_foot(ball, standing.foot(foot, 0)) >= params_.ball.radius,
              "episode start: the ball must not lie under or inside a foot");
    }
  }
  Impl& w = *impl_;
  w.engine.emplace(params_.walk, s.robot);
  w.start = s;
  w.phase_start = 0;
  w.touched = w.stepped_on = false;
  w.ignore_feet = false;
  w.ignore_phase_end = false;
  w.ball_asleep = true;
  w.clock = 0;
  w.roll.on = false;
  w.phase_length = params_.walk.half_step;
  w.state = w.system.getDefaultState();
  w.state.setTime(0);
  w.system.realizeModel(w.state);
  // The ball rests on the carpet, pressed in by its weight (Hertz: m g = k d^1.5).
  const BallParams& b = params_.ball;
  const double sag = std::pow(b.mass * 9.81 / b.stiffness, 2.0 / 3.0);
  w.ball.setQToFitTranslation(w.state, Vec3(s.ball_x, s.ball_y, b.radius - sag));
  w.ball.setUToFitVelocity(w.state, SimTK::SpatialVec(Vec3(0), Vec3(0)));
  w.system.realize(w.state, SimTK::Stage::Time);
  w.system.prescribe(w.state);
  w.integrator = std::make_unique<SimTK::RungeKuttaMersonIntegrator>(w.system);
  w.integrator->setAccuracy(params_.accuracy);
  // Never step past a report time and interpolate back: trial states beyond a phase's end would
  // see the feet where the next phase has not put them, and register touches that never happen.
  w.integrator->setAllowInterpolation(false);
  w.integrator->initialize(w.state);
  w.started = true;
  return w.observe();
}

StepResult World::step(const WalkCommand& command) {
  Impl& w = *impl_;
  if (!w.started) throw std::logic_error("World::step before reset");
  StepResult r;
  r.command = w.engine->begin_phase(command);  // throws for a non-finite command, unchanged
  w.phase_start = w.clock;
  const bool touched_before = w.touched;
  const double T = params_.walk.half_step;
  const double end = w.phase_start + T;
  // Fast path: a resting ball does not move until a foot can reach it; if none can this phase,
  // nothing is integrated, else integration starts where the feet first come within reach.
  double integrate_from = 0;
  if (params_.fast_path && (w.ball_asleep || w.roll.on)) {
    integrate_from = w.first_reach(T, params_.ball.radius);
  }
  const bool skip = integrate_from < 0;
  if (!skip && w.roll.on) {
    w.end_roll(w.phase_start + integrate_from, params_.ball.radius);  // a foot may meet it
  } else if (!skip) {
    // The prescribed velocities jump at a phase boundary: re-prescribe and restart the
    // integrator (also catching up with what was skipped).
    w.restart_at(w.phase_start + integrate_from);
  }
  auto check_field = [&](const Observation& o) {
    const double half_l = params_.field.carpet_length / 2, half_w = params_.field.carpet_width / 2;
    // The field's frame: the target goal line at x = 0, the field towards +x.
    const double cx = params_.field.length / 2;
    r.events.robot_off_field = r.events.robot_off_field || std::abs(o.robot.x - cx) > half_l ||
                               std::abs(o.robot.y) > half_w;
    r.events.ball_off_field = r.events.ball_off_field ||
                              std::abs(o.ball.x - cx) > params_.field.length / 2 ||
                              std::abs(o.ball.y) > params_.field.width / 2;
  };
  Vec3d ball_before = w.observe_at(w.phase_start).ball;
  for (double t = w.phase_start; t < end - 1e-12;) {
    t = std::min(end, t + params_.report_interval);
    if (skip || w.roll.on || t <= w.phase_start + integrate_from) {
      // Nothing is integrated: the ball rests or rolls analytically. Events at the phase end.
      if (w.trace) w.trace(w.observe_at(t));
      continue;
    }
    w.integrator->stepTo(t);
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
      if (params_.fast_path && w.try_start_roll(params_.ball)) continue;
    }
    ball_before = o.ball;
  }
  w.clock = end;
  if (skip || w.roll.on) {
    const Observation o = w.observe_at(end);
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
  r.events.stepped_on_ball = w.stepped_on;
  r.observation = w.observe_at(w.clock);
  r.events.timeout = r.observation.time >= params_.timeout;
  return r;
}

void World::set_trace(std::function<void(const Observation&)> trace) {
  impl_->trace = std::move(trace);
}

Outcome World::outcome(double max_time) {
  Impl& w = *impl_;
  if (!w.started || !w.touched) throw std::logic_error("World::outcome without a touch");
  Outcome out;
  out.touch_position = w.touch_position;
  // The feet hold their last poses (the phase clock runs past the phase: they stay still).
  w.ignore_phase_end = true;
  const BallParams& b = params_.ball;
  auto analytic_rest = [&] {
    const Impl::Roll& roll = w.roll;
    const double travel = (roll.v0 * roll.v0 - params_.rest_speed * params_.rest_speed) / (2.0 * roll.decel);
    const Vec3 c = roll.p0 + roll.dir * std::max(0.0, travel);
    out.rest_position = {c[0], c[1], c[2]};
    const double dx = out.rest_position.x - out.touch_position.x;
    const double dy = out.rest_position.y - out.touch_position.y;
    out.distance = std::hypot(dx, dy);
    out.direction = std::atan2(dy, dx);
    return out;
  };
  // Fast path: a ball that rolls freely and can never reach the resting feet again stops where
  // the analytic roll says. (In the phase clock, the feet rest at the end of the last phase.)
  auto path_clear = [&] {
    const double stop = w.roll.v0 / w.roll.decel;
    for (int k = 0; k <= 64; ++k) {
      Vec3 c, unused;
      w.ball_at(w.roll.t0 + stop * k / 64, c, unused);
      for (const Foot foot : {Foot::kLeft, Foot::kRight}) {
        if (gap_to_foot(c, w.engine->foot(foot, w.phase_length)) < b.radius + kReachMargin) {
          return false;
        }
      }
    }
    return true;
  };
  if (params_.fast_path && w.roll.on) {
    if (path_clear()) return analytic_rest();
    w.end_roll(w.clock, b.radius);
  }
  const double until = w.integrator->getState().getTime() + max_time;
  for (double t = w.integrator->getState().getTime(); t < until;) {
    t = std::min(until, t + 0.02);
    w.integrator->stepTo(t);
    if (w.trace) w.trace(w.observe());
    const Vec3 v = w.ball.getBodyOriginVelocity(w.integrator->getState());
    if (std::hypot(v[0], v[1]) < params_.rest_speed) break;
    if (params_.fast_path && w.try_start_roll(b) && path_clear()) return analytic_rest();
    w.roll.on = false;
  }
  const Vec3 c = w.ball.getBodyOriginLocation(w.integrator->getState());
  out.rest_position = {c[0], c[1], c[2]};
  const double dx = c[0] - out.touch_position.x, dy = c[1] - out.touch_position.y;
  out.distance = std::hypot(dx, dy);
  out.direction = std::atan2(dy, dx);
  return out;
}

}  // namespace fsrl::sim
