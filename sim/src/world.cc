#include "fsrl/sim/world.h"

#include <Simbody.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>

#include "fsrl/sim/carpet_motion.h"
#include "fsrl/sim/leg_kinematics.h"

namespace fsrl::sim {
namespace {

using SimTK::Real;
using SimTK::Vec3;

// The torso origin above the ground (the hips 215 mm): the legs' 203 mm reach the ankles with the
// knees bent about 60 degrees, as in a NAO's walk. The torso and the legs have no contact.
constexpr double kTorsoHeight = 0.30;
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

enum RobotBody {
  kTorso,
  kLeftFoot,
  kRightFoot,
  kLeftThigh,
  kLeftTibia,
  kRightThigh,
  kRightTibia,
  kRobotBodies
};

// A foot can reach the ball once the gap between them is below this: more than the ball's sag
// and its ringing on the carpet.
constexpr double kReachGap = 0.002;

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
  bool ignore_phase_end = false;  // outcome(): the robot holds still after the last phase
  Vec3d touch_position;

  SimTK::MultibodySystem system;
  SimTK::SimbodyMatterSubsystem matter{system};
  SimTK::GeneralForceSubsystem forces{system};
  SimTK::MobilizedBody::Free ball;
  // The robot's bodies, in the order of RobotBody, each on a Bushing prescribed from the walk.
  std::array<SimTK::MobilizedBody::Bushing, kRobotBodies> robot;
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
  double rest_height = 0;   // of the ball's centre, pressed into the carpet by its weight
  double ball_radius = 0;

  explicit Impl(const WorldParams& p);
  // The prescribed motion of robot body `which` at time `t` into the phase. Computed for all
  // bodies at once and kept until the time or the phase changes (Simbody asks for q, qdot and
  // qdotdot of each body separately).
  const SegmentMotion& prescribed(int which, double t) const;
  mutable std::array<SegmentMotion, kRobotBodies> motions;
  mutable double motions_time = std::numeric_limits<double>::quiet_NaN();
  void forget_motions() const { motions_time = std::numeric_limits<double>::quiet_NaN(); }
  Observation observe() const;
  // The robot at `time` (analytic), the ball as the integrator's state has it.
  Observation observe_at(double time) const;
  // Fast path, after a touch: the ball on the carpet, clear of the feet, travelling along a line
  // (sliding, then rolling without slip): its motion is analytic (carpet_motion.h).
  struct Glide {
    bool on = false;
    double t0 = 0;
    Vec3 p0, dir;       // the start, at the resting height, and the line of travel
    double spin_z = 0;  // spin about the vertical: kept, nothing acts on it
    std::optional<CarpetMotion> motion;
  };
  Glide glide;
  // Ball centre and velocity at `time`: analytic while gliding, else the integrator's state.
  void ball_at(double time, Vec3& position, Vec3& velocity) const;
  // The earliest time into the current phase, in [from, until], at which a foot can reach the
  // ball (the gap is below kReachGap, but still open); negative if none can.
  double first_reach(double from, double until) const;
  // No point of the swing foot moves faster than this during the current phase.
  double foot_speed_bound() const;
  // If the integrated ball now moves on the carpet along a line, clear of the feet, and no foot
  // can reach it for the rest of the phase, switches to the analytic glide and returns true.
  bool try_start_glide(const BallParams& b);
  // Puts the analytic ball into Simbody at `time` and restarts there.
  void end_glide(double time);
  void restart_at(double time);
};

namespace {

// Prescribes a Bushing (q = rotations x, y, z, then translations x, y, z in the ground frame)
// from the walk engine: robot body `which` (RobotBody).
class WalkMotion : public SimTK::Motion::Custom::Implementation {
 public:
  WalkMotion(const World::Impl* world, int which) : world_(world), which_(which) {}
  Implementation* clone() const override { return new WalkMotion(*this); }
  SimTK::Motion::Level getLevel(const SimTK::State&) const override {
    return SimTK::Motion::Position;
  }
  void calcPrescribedPosition(const SimTK::State& s, int nq, Real* q) const override {
    std::copy_n(at(s).q.begin(), nq, q);
  }
  void calcPrescribedPositionDot(const SimTK::State& s, int nq, Real* qd) const override {
    std::copy_n(at(s).qdot.begin(), nq, qd);
  }
  void calcPrescribedPositionDotDot(const SimTK::State& s, int nq, Real* qdd) const override {
    std::copy_n(at(s).qdotdot.begin(), nq, qdd);
  }

 private:
  const SegmentMotion& at(const SimTK::State& s) const {
    return world_->prescribed(which_, s.getTime() - world_->phase_start);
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
      foot(s, world_->robot[kLeftFoot], Foot::kLeft, c, v, w, force, torque);
      foot(s, world_->robot[kRightFoot], Foot::kRight, c, v, w, force, torque);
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
               const Vec3& other_velocity, double dissipation, double mu_static, double mu_dynamic,
               Vec3& force, Vec3& torque, const Vec3& w, bool rolling) const {
    const Vec3 vrel = ball_point_velocity - other_velocity;
    const double vn = ~vrel * n;
    const double fn =
        std::max(0.0, p_.stiffness * std::pow(depth, 1.5) * (1.0 - 1.5 * dissipation * vn));
    if (fn <= 0) return;
    const Vec3 vt = vrel - vn * n;
    const double slip = vt.norm();
    const double u = slip / p_.stribeck_velocity;
    const double mu = mu_dynamic + (mu_static - mu_dynamic) * std::exp(-u * u);
    const double reg = rolling ? p_.slip_regularisation : p_.foot_slip_regularisation;
    const Vec3 ft = -mu * fn * vt / std::sqrt(slip * slip + reg * reg);
    const Vec3 r = -p_.radius * n;  // centre to contact point
    force += fn * n + ft;
    torque += r % ft;
    if (rolling) {
      const Vec3 wh = w - (~w * n) * n;
      const double wn = wh.norm();
      const double spin_reg = p_.slip_regularisation / p_.radius;
      torque +=
          -p_.rolling_resistance * p_.radius * fn * wh / std::sqrt(wn * wn + spin_reg * spin_reg);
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
  ball = SimTK::MobilizedBody::Free(matter.Ground(), SimTK::Transform(), ball_body,
                                    SimTK::Transform());
  // The robot is kinematic: its masses do not matter to the ball; the NAO's, as uniform boxes
  // (torso 100 x 120 x 190 mm, feet their collision boxes) and rods (the leg segments, their
  // centres halfway down).
  const LegGeometry legs;
  const SimTK::Body::Rigid torso_body(
      SimTK::MassProperties(1.05, Vec3(0), SimTK::UnitInertia::brick(0.05, 0.06, 0.095)));
  const SimTK::Body::Rigid foot_body(SimTK::MassProperties(
      0.172, Vec3(0), SimTK::UnitInertia::brick(kFootHalf[0], kFootHalf[1], kFootHalf[2])));
  auto segment_body = [](double mass, double length) {
    const Vec3 centre(0, 0, -length / 2);
    return SimTK::Body::Rigid(SimTK::MassProperties(
        mass, centre,
        SimTK::UnitInertia::cylinderAlongZ(0.02, length / 2).shiftFromCentroid(-centre)));
  };
  const SimTK::Body::Rigid thigh_body = segment_body(0.390, legs.thigh);
  const SimTK::Body::Rigid tibia_body = segment_body(0.301, legs.tibia);
  for (int i = 0; i < kRobotBodies; ++i) {
    const SimTK::Body::Rigid& body = i == kTorso                             ? torso_body
                                     : (i == kLeftFoot || i == kRightFoot)   ? foot_body
                                     : (i == kLeftThigh || i == kRightThigh) ? thigh_body
                                                                             : tibia_body;
    robot[i] = SimTK::MobilizedBody::Bushing(matter.Ground(), SimTK::Transform(), body,
                                             SimTK::Transform());
    SimTK::Motion::Custom(robot[i], new WalkMotion(this, i));
  }
  SimTK::Force::Gravity(forces, matter, -SimTK::ZAxis, 9.81);
  SimTK::Force::Custom(forces, new BallContact(this, b));
  system.realizeTopology();
  ball_radius = b.radius;
  // Hertz: m g = k d^1.5.
  rest_height = b.radius - std::pow(b.mass * 9.81 / b.stiffness, 2.0 / 3.0);
}

const SegmentMotion& World::Impl::prescribed(int which, double t) const {
  if (!engine) return motions[which];
  if (t == motions_time) return motions[which];
  // After the last phase (outcome()) the robot holds still where the phase ended.
  const double T = engine->params().half_step;
  const double at = ignore_phase_end ? T : std::min(t, T);
  FootState body = engine->body(at), left = engine->foot(Foot::kLeft, at),
            right = engine->foot(Foot::kRight, at);
  if (ignore_phase_end) {
    for (FootState* f : {&body, &left, &right}) {
      f->velocity = f->acceleration = {};
      f->vz = f->az = 0;
    }
  }
  auto planar = [](const FootState& f, double height) {
    return SegmentMotion{{0, 0, f.pose.theta, f.pose.x, f.pose.y, f.z + height},
                         {0, 0, f.velocity.omega, f.velocity.vx, f.velocity.vy, f.vz},
                         {0, 0, f.acceleration.omega, f.acceleration.vx, f.acceleration.vy, f.az}};
  };
  motions[kTorso] = planar(body, kTorsoHeight);
  motions[kLeftFoot] = planar(left, kFootHalf[2]);
  motions[kRightFoot] = planar(right, kFootHalf[2]);
  const LegMotion l = leg_motion(body, kTorsoHeight, left, Foot::kLeft);
  const LegMotion r = leg_motion(body, kTorsoHeight, right, Foot::kRight);
  motions[kLeftThigh] = l.thigh;
  motions[kLeftTibia] = l.tibia;
  motions[kRightThigh] = r.thigh;
  motions[kRightTibia] = r.tibia;
  motions_time = t;
  return motions[which];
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

void World::Impl::ball_at(double time, Vec3& position, Vec3& velocity) const {
  if (!glide.on) {
    position = ball.getBodyOriginLocation(integrator->getState());
    velocity = ball.getBodyOriginVelocity(integrator->getState());
    return;
  }
  const CarpetMotion::Point p = glide.motion->at(std::max(0.0, time - glide.t0));
  position = glide.p0 + glide.dir * p.distance;
  velocity = glide.dir * p.speed;
}

// Conservative advancement along the analytic paths of the feet and the ball: the gap cannot
// close faster than their speed bounds, so the next look is as far ahead as the gap allows.
double World::Impl::first_reach(double from, double until) const {
  const double speed = foot_speed_bound() + (glide.on ? glide.motion->top_speed() : 0.0);
  for (double t = from;;) {
    Vec3 c, unused;
    ball_at(phase_start + t, c, unused);
    double gap = std::numeric_limits<double>::infinity();
    for (const Foot foot : {Foot::kLeft, Foot::kRight}) {
      gap = std::min(gap, gap_to_foot(c, engine->foot(foot, t)) - ball_radius);
    }
    if (gap < kReachGap) return t;
    if (t >= until || speed <= 0) return -1.0;
    t = std::min(until, t + (gap - kReachGap / 2) / speed);
  }
}

// The quintic blend peaks at 15/8 of its mean rate; the raised-cosine lift at pi h / T.
double World::Impl::foot_speed_bound() const {
  const double T = engine->params().half_step;
  const Foot swing = engine->swing_foot();
  const Pose2 a = engine->foot(swing, 0).pose, b = engine->foot(swing, T).pose;
  const double corner = std::hypot(kFootHalf[0], kFootHalf[1]);
  const double travel = std::hypot(b.x - a.x, b.y - a.y) + corner * std::abs(b.theta - a.theta);
  return (15.0 / 8.0 * travel + M_PI * engine->params().foot_lift) / T;
}

bool World::Impl::try_start_glide(const BallParams& b) {
  const SimTK::State& now = integrator->getState();
  const Vec3 c = ball.getBodyOriginLocation(now);
  const Vec3 v = ball.getBodyOriginVelocity(now);
  const Vec3 om = ball.getBodyAngularVelocity(now);
  const double speed = std::hypot(v[0], v[1]);
  // On the carpet (ringing on it, or in a hop of well under a millimetre) and moving.
  if (!(c[2] < b.radius + 1e-3 && std::abs(v[2]) < 0.1 && speed > 0)) return false;
  const Vec3 dir(v[0] / speed, v[1] / speed, 0);
  // No spin about the line of travel: it would turn the slip sideways (at most 1 mm/s of it).
  if (std::abs(~om * dir) * b.radius > 1e-3) return false;
  const Vec3 axis(-dir[1], dir[0], 0);  // z x dir: the axis of rolling forward
  const CarpetMotion::Ball carpet{b.radius, b.inertia_factor, b.ground_friction_dynamic,
                                  b.rolling_resistance};
  glide.motion = CarpetMotion::plan(carpet, speed, ~om * axis);
  if (!glide.motion) return false;
  glide.on = true;
  glide.t0 = now.getTime();
  glide.p0 = Vec3(c[0], c[1], rest_height);
  glide.dir = dir;
  glide.spin_z = om[2];
  // Clear of the feet for the rest of this phase (the feet hold still after the last one)?
  if (first_reach(std::min(phase_length, now.getTime() - phase_start), phase_length) >= 0) {
    glide.on = false;
  }
  return glide.on;
}

void World::Impl::end_glide(double time) {
  const CarpetMotion::Point p = glide.motion->at(std::max(0.0, time - glide.t0));
  glide.on = false;
  SimTK::State s = integrator->getState();
  s.setTime(time);
  ball.setQToFitTranslation(s, glide.p0 + glide.dir * p.distance);
  const Vec3 axis(-glide.dir[1], glide.dir[0], 0);
  ball.setUToFitVelocity(
      s, SimTK::SpatialVec(axis * p.spin + Vec3(0, 0, glide.spin_z), glide.dir * p.speed));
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
  w.state = w.system.getDefaultState();
  w.state.setTime(0);
  w.system.realizeModel(w.state);
  w.ball.setQToFitTranslation(w.state, Vec3(s.ball_x, s.ball_y, w.rest_height));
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
  w.forget_motions();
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
    if (skip || w.glide.on || t <= w.phase_start + integrate_from) {
      // Nothing is integrated: the ball rests or glides analytically. Events at the phase end.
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
      if (params_.fast_path && w.try_start_glide(params_.ball)) continue;
    }
    ball_before = o.ball;
  }
  w.clock = end;
  if (skip || w.glide.on) {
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

RobotFrames World::robot_frames() const {
  const Impl& w = *impl_;
  if (!w.started) throw std::logic_error("World::robot_frames before reset");
  SimTK::State s = w.integrator->getState();
  s.setTime(w.clock);
  w.system.realize(s, SimTK::Stage::Time);
  w.system.prescribe(s);
  w.system.realize(s, SimTK::Stage::Position);
  auto frame = [&](int body) {
    const SimTK::Transform& X = w.robot[body].getBodyTransform(s);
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
  if (!w.started || !w.touched) throw std::logic_error("World::outcome without a touch");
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
  auto analytic_rest = [&] {
    const Impl::Glide& g = w.glide;
    const double travel = g.motion->at(g.motion->time_to_speed(params_.rest_speed)).distance;
    return rest_at(g.p0 + g.dir * travel);
  };
  // Fast path: a gliding ball that can never reach the resting feet again stops where the
  // analytic glide says. (In the phase clock, the feet rest at the end of the last phase.)
  auto path_clear = [&] {
    const double stop = w.glide.t0 + w.glide.motion->stop_time() - w.phase_start;
    return w.first_reach(w.clock - w.phase_start, std::max(stop, w.clock - w.phase_start)) < 0;
  };
  if (params_.fast_path && w.glide.on) {
    if (path_clear()) return analytic_rest();
    w.end_glide(w.clock);
  } else {
    w.restart_at(w.clock);  // the robot stopped: prescribe it so
  }
  const double until = w.integrator->getState().getTime() + max_time;
  for (double t = w.integrator->getState().getTime(); t < until;) {
    t = std::min(until, t + 0.02);
    w.integrator->stepTo(t);
    if (w.trace) w.trace(w.observe());
    const Vec3 v = w.ball.getBodyOriginVelocity(w.integrator->getState());
    if (std::hypot(v[0], v[1]) < params_.rest_speed) break;
    if (params_.fast_path && w.try_start_glide(b) && path_clear()) return analytic_rest();
    w.glide.on = false;
  }
  return rest_at(w.ball.getBodyOriginLocation(w.integrator->getState()));
}

}  // namespace fsrl::sim
