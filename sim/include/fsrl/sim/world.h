#pragma once
/// @file
/// The Simbody world of the in-walk kick: an SPL field, a NAO-sized biped whose torso, legs
/// (thigh and tibia each) and feet are moved kinematically by the walk engine (prescribed motion
/// with the engine's analytic positions, velocities and accelerations), and a free ball with
/// Hunt-Crossley contact, regularised Stribeck friction and rolling resistance against the ground
/// and both feet.
///
/// See docs/simulator.md for the model, the calibration and the fast path.
///
/// Determinism: the same parameters, reset and commands give the same results bit for bit on
/// the same build, whatever episodes the World ran before. Thread safety: one World per thread. Not real-time: this is the trainer's.

#include <array>
#include <cmath>
#include <functional>
#include <memory>
#include "fsrl/error.h"

#include "fsrl/sim/walk_engine.h"

namespace fsrl::sim {

struct Vec3d {
  double x = 0, y = 0, z = 0;
};

struct BallParams {
  double radius = 0.050;            ///< SPL ball, 100 mm
  double mass = 0.045;              ///< [kg]
  double inertia_factor = 0.4;      ///< I = f m r^2 (0.4: solid foam sphere)
  double stiffness = 3.0e5;         ///< Hertz k in F = k d^1.5 [N/m^1.5]
  double ground_dissipation = 2.0;  ///< Hunt-Crossley c against the carpet [s/m]
  double foot_dissipation = 0.3;    ///< against a foot [s/m]
  double ground_friction_static = 0.6, ground_friction_dynamic = 0.4;
  double foot_friction = 0.5;
  double stribeck_velocity = 0.01;  ///< [m/s]
  /// [m/s] below which friction fades linearly: 1 cm/s, the transition velocity of Simbody's own
  /// HuntCrossleyForce; 1 mm/s gave the same kicks (within 2 mm) at 5x the cost (stiff sticking).
  double slip_regularisation = 0.01;
  /// The same between the ball and a foot [m/s]. At 1 cm/s, sticking during the 10 ms of a kick
  /// holds the integrator to 0.2 ms steps; 3 cm/s halves a kick episode's cost and changes the
  /// scripted kick by 2 mm (1.567 to 1.569 m).
  double foot_slip_regularisation = 0.03;
  /// Rolling resistance coefficient: torque mu_r r F_n against rolling; the rolling deceleration
  /// is mu_r g / (1 + inertia_factor). 0.017 (0.12 m/s^2) is calibrated so that the best
  /// straight kick at full speed rolls about 1.5 m, the paper's task (docs/simulator.md);
  /// B-Human's real-carpet estimate, 0.35 m/s^2 (mu_r 0.05), gives 0.45 m.
  double rolling_resistance = 0.017;
};

struct FieldParams {
  double length = 9.0, width = 6.0;  ///< inside the lines [m]
  double carpet_length = 10.4, carpet_width = 7.4;
  /// In the field's frame (the target goal line at x = 0, the field towards +x): whether a point
  /// lies beyond the carpet's edge, or beyond the field lines (false for non-finite values).
  bool off_carpet(double x, double y) const {
    return std::abs(x - length / 2) > carpet_length / 2 || std::abs(y) > carpet_width / 2;
  }
  bool off_lines(double x, double y) const {
    return std::abs(x - length / 2) > length / 2 || std::abs(y) > width / 2;
  }
};

struct WorldParams {
  WalkParams walk;
  BallParams ball;
  FieldParams field;
  /// Runge-Kutta-Merson accuracy. 1e-3 lets a resting ball ring off the carpet (+0.15 mm,
  /// above its 0.13 mm sag); 1e-4 keeps it within 13 um for 1.5x the cost (docs/simulator.md).
  double accuracy = 1e-4;
  double report_interval = 0.005;  ///< events are checked this often [s]
  double timeout = 200.0;          ///< episode time limit [s]
  double rest_speed = 0.005;       ///< the ball is at rest below this speed [m/s]
  /// Fast path (docs/simulator.md): a resting ball that no foot can reach during a phase is not
  /// integrated (the phase is advanced analytically), and a ball on the carpet clear of the feet
  /// glides in closed form (carpet_motion.h). false: integrate everything (the reference).
  bool fast_path = true;
  /// On the fast path, what integrates the ball while it is integrated: Simbody (a system of the
  /// ball alone; the kick world's, whose published figures were measured with it) or the ball's
  /// own equations (the same forces, about 40 times cheaper; the soccer field's). Both are held
  /// to full integration (docs/simulator.md, "Fast path").
  enum class BallIntegrator { kSimbody, kOwnEquations };
  BallIntegrator ball_integrator = BallIntegrator::kSimbody;
};

struct EpisodeStart {
  Pose2 robot;  ///< body pose on the ground
  double ball_x = 0, ball_y = 0;
  double target_x = 0, target_y = 0;  ///< the kick target (goal centre)
};

struct Observation {
  Pose2 robot, left_foot, right_foot;
  Vec3d ball, ball_velocity;
  int phase_type = 0;     ///< 1: the left foot ends this phase in front
  double phase_time = 0;  ///< time into the current phase [s]
  double time = 0;        ///< simulated time since reset [s]
  double target_x = 0, target_y = 0;
};

struct Events {
  bool touched = false;  ///< the episode's first touch happened during this step
  Foot touch_foot = Foot::kLeft;
  double touch_time = 0;
  /// A foot touched the ball during this step (any touch: the first, or one after it), first
  /// at `contact_time` with `contact_foot`. As for the first touch, a contact is noted where the
  /// contact force acts, trial states of the integrator included.
  bool contact = false;
  Foot contact_foot = Foot::kLeft;
  double contact_time = 0;
  bool stepped_on_ball = false;  ///< a foot came down on top of the ball
  bool ball_at_rest = false;     ///< after a touch, the ball stopped
  bool robot_off_field = false;  ///< body centre left the carpet
  bool ball_off_field = false;   ///< ball centre left the field lines
  bool timeout = false;
};

struct StepResult {
  Observation observation;
  Events events;
  WalkCommand command;  ///< the command the phase held (clipped, change-limited)
};

/// A body's frame in the ground frame: origin and rotation (row-major; columns: the body's axes).
struct BodyFrame {
  Vec3d origin;
  std::array<double, 9> rotation{};
};

/// The robot's bodies as Simbody holds them. Torso: the NAO's torso frame (hips 85 mm below its
/// origin), x forward, z up. Feet: the collision box's centre. Leg segments (leg_kinematics.h):
/// origin at the upper joint, z up along the segment, y the knee's axis.
struct RobotFrames {
  BodyFrame torso, left_foot, right_foot, left_thigh, left_tibia, right_thigh, right_tibia;
};

/// Where a touched ball ends up, and the direction of its travel (for psi and alpha errors).
struct Outcome {
  Vec3d touch_position;  ///< ball centre at the first touch
  Vec3d rest_position;   ///< where it comes to rest
  double direction = 0;  ///< heading of its travel [rad], from touch to rest
  double distance = 0;   ///< from touch to rest [m]
};

class World {
 public:
  /// @throws fsrl::Error naming a bad parameter.
  explicit World(const WorldParams& params = {});
  ~World();
  World(const World&) = delete;
  World& operator=(const World&) = delete;

  /// Starts an episode. @throws fsrl::Error for a non-finite or off-carpet start, or
  /// a ball under the robot's feet; the world is left as it was. If Simbody fails after those
  /// checks, the world refuses step() (fsrl::UsageError) until a reset succeeds.
  Observation reset(const EpisodeStart& start);

  /// Runs one walk phase with `command` (clipped by the walk engine's documented rule).
  /// @throws fsrl::Error for a non-finite command (nothing is changed), fsrl::UsageError
  /// before reset().
  StepResult step(const WalkCommand& command);

  /// After a touch: integrates the ball alone (no further contact with the robot) until it is at
  /// rest or `max_time` seconds have passed. @throws fsrl::UsageError if there was no touch.
  Outcome outcome(double max_time = 30.0);

  const WorldParams& params() const { return params_; }

  /// The robot's bodies now, from the Simbody state (for visualisers and checks).
  /// @throws fsrl::UsageError before reset().
  RobotFrames robot_frames() const;
  /// The same at `time` of the phase being run, e.g. a trace callback's observation time (the
  /// bodies are prescribed: they are known at any time of the phase; during outcome() the robot
  /// holds the pose it ended the last phase in). @throws fsrl::UsageError before reset().
  RobotFrames robot_frames(double time) const;

  /// Called with the observation at every report interval of step() and outcome(), e.g. to draw
  /// an episode. Empty: no tracing.
  void set_trace(std::function<void(const Observation&)> trace);

  struct Impl;  ///< opaque: the Simbody system (public only so its callbacks can name it)

 private:
  WorldParams params_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace fsrl::sim
