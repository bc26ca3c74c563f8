#pragma once
// Internal to fsrl_sim: the world's state (World::Impl) and what its parts share. The parts, by
// concept: world_assembly.cc (the multibody system), walk_motion.cc (the robot's prescribed
// motion), ball_contact.cc (the ball's contact wrench), ball_ode.cc (the fast path's integrated
// ball), ball_glide.cc (the fast path: the ball's analytic glide and when a foot can reach it),
// world.cc (episodes: reset, step, outcome).

#include <Simbody.h>

#include <array>
#include <functional>
#include <limits>
#include <memory>
#include <optional>

#include "fsrl/sim/carpet_motion.h"
#include "fsrl/sim/leg_kinematics.h"
#include "fsrl/sim/world.h"
#include "ball_ode.h"

namespace fsrl::sim {

using SimTK::Real;
using SimTK::Vec3;

// The torso origin above the ground (the hips 215 mm): the legs' 203 mm reach the ankles with the
// knees bent about 60 degrees, as in a NAO's walk. The torso and the legs have no contact.
inline constexpr double kTorsoHeight = 0.30;
inline constexpr double kGravity = 9.81;  // [m/s^2]
inline const Vec3 kFootHalf(0.075, 0.0375, 0.015);  // NAO foot collision box 150 x 75 x 30 mm
inline const Vec3 kTorsoHalf(0.05, 0.06, 0.095);     // the torso as a uniform box, 100 x 120 x 190 mm
inline constexpr double kSegmentRadius = 0.02;       // thighs and tibias as rods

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
inline constexpr double kReachGap = 0.002;

// Distance from a point (the ball's centre) to a foot's collision box, from the walk engine's
// pose of that foot (sole centre, height and yaw).
double gap_to_foot(const Vec3& c, const FootState& f);

// A Simbody system of the free ball, gravity and the ball's contact force, with the robot's bodies
// on Bushings prescribed from the walk (`whole_robot`, the biped) or without them (the ball
// alone). The ball meets the same forces in both: the robot is kinematic, nothing acts back on
// it, and the contact force reads the feet's boxes from the prescribed motion itself.
struct Multibody {
  Multibody(const World::Impl& world, const BallParams& b, bool whole_robot);
  Multibody(const Multibody&) = delete;
  Multibody& operator=(const Multibody&) = delete;
  SimTK::MultibodySystem system;
  SimTK::SimbodyMatterSubsystem matter{system};
  SimTK::GeneralForceSubsystem forces{system};
  SimTK::MobilizedBody::Free ball;
  // The robot's bodies, in the order of RobotBody; empty handles without the whole robot.
  std::array<SimTK::MobilizedBody::Bushing, kRobotBodies> robot;

 private:
  void add_robot(const World::Impl& world);
};

// The ball's contact wrench at time `t` (the carpet and the feet where the walk prescribes them;
// not gravity) from its centre `c`, velocity `v` and spin `w` in the ground frame, added to
// `force` and `torque` (about the centre); notes the touches in `world` (ball_contact.cc).
void ball_contact_wrench(const World::Impl& world, const BallParams& p, double t, const Vec3& c, const Vec3& v,
                         const Vec3& w, Vec3& force, Vec3& torque);

struct World::Impl {
  // What the prescribed motions and the contact force read; owned here, read by Simbody.
  std::optional<WalkEngine> engine;
  double phase_start = 0;
  // Touch bookkeeping written by the contact force (mutable: forces are const in Simbody).
  mutable bool touched = false, stepped_on = false;
  mutable double touch_time = 0;
  mutable Foot touch_foot = Foot::kLeft;
  // The same for the current step alone (every touch, not only the first): cleared by step().
  mutable bool contact = false;
  mutable double contact_time = 0;
  mutable Foot contact_foot = Foot::kLeft;
  bool ignore_feet = false;
  bool ignore_phase_end = false;  // outcome(): the robot holds still after the last phase
  Vec3d touch_position;

  // The biped with all its bodies: integrated without the fast path, and the robot's frames.
  Multibody biped;
  // The ball alone: what the fast path integrates with Simbody (a kick episode in 60 % of the time).
  Multibody ball_alone;
  // The Simbody system the integrator runs and its ball: `ball_alone`'s on the fast path, else
  // `biped`'s (unused where `ode` integrates the ball).
  SimTK::MultibodySystem& system;
  const SimTK::MobilizedBody::Free& ball;
  SimTK::RungeKuttaMersonIntegrator integrator;  // restarted by each reset
  SimTK::State fresh_state;  // the system's default state, its model realized, at time 0
  // The biped's state that robot_frames() moves to a time and realizes (built once: a default
  // state costs allocations each time).
  mutable SimTK::State frames_state;
  // The fast path's ball by its own equations (BallIntegrator::kOwnEquations; ball_ode.h).
  std::optional<BallOde> ode;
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
  // The prescribed motion of robot body `which` at time `t` into the phase. Computed for the
  // torso and the feet at once, for the four leg segments (inverse kinematics) when one of them
  // is asked for, and kept until the time or the phase changes (Simbody asks for q, qdot and
  // qdotdot of each body separately).
  const SegmentMotion& prescribed(int which, double t) const;
  mutable std::array<SegmentMotion, kRobotBodies> motions;
  mutable double motions_time = std::numeric_limits<double>::quiet_NaN();
  mutable double legs_time = std::numeric_limits<double>::quiet_NaN();
  void forget_motions() const {
    motions_time = legs_time = std::numeric_limits<double>::quiet_NaN();
  }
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
  // Puts the analytic ball into the integrator at `time` and restarts there.
  void end_glide(double time);
  // Restarts the integrator at `time` (the robot prescribed from there); a ball whose
  // integrated state is at another time (it rested, not integrated) is put at rest there.
  void restart_at(double time);
  // The integrated ball (`ode`, else Simbody's `system`): its time, centre,
  // velocity and spin; putting it somewhere restarts the integrator there.
  double ball_time() const;
  void integrated_ball(Vec3& c, Vec3& v, Vec3& w) const;
  void start_ball(double time, const Vec3& c, const Vec3& v, const Vec3& w);
  void advance_ball(double time);
  void restart_simbody();
};

// The Simbody parts that read the world's state; Simbody takes ownership of what these return.
// Prescribes robot body `which` (RobotBody) from the walk engine (walk_motion.cc).
SimTK::Motion::Custom::Implementation* new_walk_motion(const World::Impl* world, int which);
// All contacts of `system`'s ball: the carpet and the feet where the walk prescribes them
// (ball_contact.cc).
SimTK::Force::Custom::Implementation* new_ball_contact(const World::Impl* world, const Multibody* system,
                                                       const BallParams& params);

}  // namespace fsrl::sim
