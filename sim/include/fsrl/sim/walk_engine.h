#pragma once
/// @file
/// An omnidirectional walk engine in the spirit of B-Human's: a velocity command
/// (vx, vy, vtheta) is read once per half-step (phase) and held for that phase; it is clipped to
/// the engine's limits and its change per phase is limited. The body moves with the command's
/// constant twist during a phase; the support foot stays on the ground; the swing foot travels
/// on a smooth arc with lift to where it lands beside the body, half a step ahead (so after a
/// phase with vx > 0 the foot that just landed is the front one: phaseType).
///
/// Everything is analytic: poses, velocities and accelerations of the body and both feet at any
/// time of the current phase, exact for the simulator's prescribed motion.
///
/// Units: metres, radians, seconds. Frames: world x forward at theta 0, y left, z up. Angles
/// are continuous, never wrapped (a robot that turns twice has theta 4 pi): they are prescribed
/// coordinates of the simulator.
/// Thread safety: a WalkEngine is a plain value; use one per simulated robot.

#include <array>
#include <string>

#include "fsrl/error.h"

namespace fsrl::sim {

struct Pose2 {
  double x = 0, y = 0, theta = 0;
};

/// A 2-D rigid motion rate: linear velocity in the world frame and angular rate.
struct Twist2 {
  double vx = 0, vy = 0, omega = 0;
};

/// The velocity command, in the body frame.
struct WalkCommand {
  double vx = 0;      ///< forward [m/s]
  double vy = 0;      ///< left [m/s]
  double vtheta = 0;  ///< counter-clockwise [rad/s]
};

struct WalkParams {
  double half_step = 0.2625;      ///< phase duration [s] (B-Human: step cycle 525 ms)
  double max_forward = 0.120;     ///< [m/s]
  double max_backward = 0.080;    ///< [m/s]
  double max_side = 0.050;        ///< [m/s] (the paper's 70 mm/s exceeds it: clipped)
  double max_turn = 0.5;          ///< [rad/s] (the paper's 30 deg/s = 0.52 rad/s: clipped)
  /// Largest change of each command component from one phase to the next, as a fraction of
  /// its range (the authors' prototype: one third).
  double max_change_fraction = 1.0 / 3.0;
  double hip_offset_y = 0.050;    ///< feet rest this far left and right of the body centre
  double foot_lift = 0.017;       ///< swing foot apex height above the ground [m]

  /// @throws fsrl::Error naming the first non-finite or non-positive field.
  void validate() const;
};

enum class Foot { kLeft = 0, kRight = 1 };

/// Full kinematic state of a foot (its sole centre) or the body at one instant.
struct FootState {
  Pose2 pose;
  double z = 0;       ///< sole height above the ground
  Twist2 velocity;    ///< world-frame linear velocity and yaw rate
  double vz = 0;
  Twist2 acceleration;
  double az = 0;
};

class WalkEngine {
 public:
  /// Standing still at `body`, feet side by side, the left one about to swing.
  explicit WalkEngine(const WalkParams& params, const Pose2& body = {});

  /// Starts the next phase with `request`: clips it to the limits (backward and forward
  /// separately), then limits its change from the previous phase's command. Returns the command
  /// the phase will hold. Requires: finite request (fsrl::Error otherwise; the state
  /// is unchanged).
  WalkCommand begin_phase(const WalkCommand& request);

  /// The command that the current phase holds.
  const WalkCommand& command() const { return command_; }
  /// Number of phases begun.
  long phase_index() const { return phase_index_; }
  /// The swinging foot of the current phase.
  Foot swing_foot() const { return swing_; }
  /// phaseType: 1 if the left foot is in front of the right one in the body frame at the end
  /// of the current phase, else 0 (the paper's binary state).
  int phase_type() const;

  const WalkParams& params() const { return params_; }

  /// Body (torso centre projected on the ground) at `t` seconds into the current phase
  /// (0 <= t <= half_step).
  FootState body(double t) const;
  /// A foot at `t` seconds into the current phase.
  FootState foot(Foot which, double t) const;

 private:
  Pose2 body_at(double t) const;
  WalkParams params_;
  WalkCommand command_;
  Pose2 body_start_;                 // body pose when the phase began
  std::array<Pose2, 2> foot_start_;  // feet poses when the phase began
  Pose2 swing_target_;               // where the swing foot lands (world)
  Foot swing_ = Foot::kLeft;
  long phase_index_ = 0;
};

/// Pose reached from `start` after moving for `t` seconds with the constant body-frame command
/// `c` (exact SE(2) integration: an arc when turning).
Pose2 integrate(const Pose2& start, const WalkCommand& c, double t);

}  // namespace fsrl::sim
