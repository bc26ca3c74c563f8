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
  EpisodeStart start;
  std::function<void(const Observation&)> trace;

  explicit Impl(const WorldParams& p);
  FootState prescribed(int which, double t) const;
  Observation observe() const;
  bool foot_can_reach_ball(double half_step, double radius) const;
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

Observation World::Impl::observe() const {
  Observation o;
  const SimTK::State& now = integrator->getState();  // realized by the integrator
  const double t_phase = now.getTime() - phase_start;
  o.robot = engine->body(std::min(t_phase, engine->params().half_step)).pose;
  o.left_foot = engine->foot(Foot::kLeft, t_phase).pose;
  o.right_foot = engine->foot(Foot::kRight, t_phase).pose;
  const Vec3 c = ball.getBodyOriginLocation(now);
  const Vec3 v = ball.getBodyOriginVelocity(now);
  o.ball = {c[0], c[1], c[2]};
  o.ball_velocity = {v[0], v[1], v[2]};
  o.phase_type = engine->phase_type();
  o.phase_time = t_phase;
  o.time = now.getTime();
  o.target_x = start.target_x;
  o.target_y = start.target_y;
  return o;
}

// Whether a foot box comes within reach of the ball during the current phase, from the walk
// engine's analytic trajectory sampled 32 times; the margin covers the foot's travel between
// samples (at most 4 mm) and the ball's sag.
bool World::Impl::foot_can_reach_ball(double half_step, double radius) const {
  const Vec3 c = ball.getBodyOriginLocation(integrator->getState());
  constexpr int kSamples = 32;
  constexpr double kMargin = 0.01;
  for (int k = 0; k <= kSamples; ++k) {
    const double t = half_step * k / kSamples;
    for (const Foot foot : {Foot::kLeft, Foot::kRight}) {
      const FootState f = engine->foot(foot, t);
      const double dx = c[0] - f.pose.x, dy = c[1] - f.pose.y;
      const double cs = std::cos(f.pose.theta), sn = std::sin(f.pose.theta);
      const Vec3 local(cs * dx + sn * dy, -sn * dx + cs * dy, c[2] - (f.z + kFootHalf[2]));
      Vec3 gap;
      for (int i = 0; i < 3; ++i) gap[i] = local[i] - std::clamp(local[i], -kFootHalf[i], kFootHalf[i]);
      if (gap.norm() < radius + kMargin) return true;
    }
  }
  return false;
}

// Puts the live state at `time` (the ball as it is, at rest) and restarts the integrator there.
void World::Impl::restart_at(double time) {
  SimTK::State s = integrator->getState();
  s.setTime(time);
  ball.setUToFitVelocity(s, SimTK::SpatialVec(Vec3(0), Vec3(0)));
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
  Impl& w = *impl_;
  w.engine.emplace(params_.walk, s.robot);
  w.start = s;
  w.phase_start = 0;
  w.touched = w.stepped_on = false;
  w.ignore_feet = false;
  w.ignore_phase_end = false;
  w.ball_asleep = true;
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
  // A new phase: the prescribed velocities jump. Re-prescribe and restart the integrator there.
  SimTK::State s = w.integrator->getState();
  w.phase_start = s.getTime();
  s.invalidateAllCacheAtOrAbove(SimTK::Stage::Time);
  w.system.realize(s, SimTK::Stage::Time);
  w.system.prescribe(s);
  w.integrator->initialize(s);
  const bool touched_before = w.touched;
  const double T = params_.walk.half_step;
  const double end = w.phase_start + T;
  // Fast path: a resting ball out of every foot's reach does not move this phase.
  const bool skip = params_.fast_path && w.ball_asleep &&
                    !w.foot_can_reach_ball(T, params_.ball.radius);
  Vec3d ball_before = w.observe().ball;
  for (double t = w.phase_start; t < end - 1e-12;) {
    t = std::min(end, t + params_.report_interval);
    Observation o;
    if (skip) {
      o = w.observe();  // the ball as it rests; the robot where the walk engine has it at t
      const double tp = t - w.phase_start;
      o.robot = w.engine->body(tp).pose;
      o.left_foot = w.engine->foot(Foot::kLeft, tp).pose;
      o.right_foot = w.engine->foot(Foot::kRight, tp).pose;
      o.phase_time = tp;
      o.time = t;
    } else {
      w.integrator->stepTo(t);
      o = w.observe();
    }
    if (w.trace) w.trace(o);
    const double half_l = params_.field.carpet_length / 2, half_w = params_.field.carpet_width / 2;
    // The field's frame: the target goal line at x = 0, the field towards +x.
    const double cx = params_.field.length / 2;
    r.events.robot_off_field = r.events.robot_off_field || std::abs(o.robot.x - cx) > half_l ||
                               std::abs(o.robot.y) > half_w;
    r.events.ball_off_field = r.events.ball_off_field ||
                              std::abs(o.ball.x - cx) > params_.field.length / 2 ||
                              std::abs(o.ball.y) > params_.field.width / 2;
    if (w.touched && !touched_before && !r.events.touched) {
      r.events.touched = true;
      w.touch_position = ball_before;  // the resting ball, just before the foot met it
    }
    if (w.touched) {
      const double speed = std::hypot(o.ball_velocity.x, o.ball_velocity.y);
      r.events.ball_at_rest = speed < params_.rest_speed && o.time > w.touch_time + 0.05;
    }
    ball_before = o.ball;
  }
  if (skip) w.restart_at(end);
  if (w.touched) w.ball_asleep = false;
  if (r.events.touched) {
    r.events.touch_foot = w.touch_foot;
    r.events.touch_time = w.touch_time;
  }
  r.events.stepped_on_ball = w.stepped_on;
  r.observation = w.observe();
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
  const double until = w.integrator->getState().getTime() + max_time;
  for (double t = w.integrator->getState().getTime(); t < until;) {
    t = std::min(until, t + 0.02);
    w.integrator->stepTo(t);
    if (w.trace) w.trace(w.observe());
    const SimTK::State& now = w.integrator->getState();
    const Vec3 v = w.ball.getBodyOriginVelocity(now);
    const double speed = std::hypot(v[0], v[1]);
    if (speed < params_.rest_speed) break;
    if (!params_.fast_path) continue;
    // Fast path: once the ball rolls without slip on the carpet, clear of the feet, only rolling
    // resistance acts: a constant deceleration mu_r g / (1 + I / (m r^2)) along a straight line.
    const Vec3 c = w.ball.getBodyOriginLocation(now);
    const Vec3 om = w.ball.getBodyAngularVelocity(now);
    const Vec3 slip = v + om % Vec3(0, 0, -b.radius);
    const bool on_carpet = c[2] < b.radius && std::abs(v[2]) < 0.01;
    const bool clear = !w.foot_can_reach_ball(0.0, b.radius);
    if (on_carpet && clear && slip.norm() < 0.005) {
      const double a = b.rolling_resistance * 9.81 / (1.0 + b.inertia_factor);
      const double travel = (speed * speed - params_.rest_speed * params_.rest_speed) / (2.0 * a);
      out.rest_position = {c[0] + v[0] / speed * travel, c[1] + v[1] / speed * travel, c[2]};
      const double dx = out.rest_position.x - out.touch_position.x;
      const double dy = out.rest_position.y - out.touch_position.y;
      out.distance = std::hypot(dx, dy);
      out.direction = std::atan2(dy, dx);
      return out;
    }
  }
  const Vec3 c = w.ball.getBodyOriginLocation(w.integrator->getState());
  out.rest_position = {c[0], c[1], c[2]};
  const double dx = c[0] - out.touch_position.x, dy = c[1] - out.touch_position.y;
  out.distance = std::hypot(dx, dy);
  out.direction = std::atan2(dy, dx);
  return out;
}

}  // namespace fsrl::sim
