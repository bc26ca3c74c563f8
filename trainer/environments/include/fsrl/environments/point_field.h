#pragma once
/// @file
/// `point_field`: the authors' own dribbling world (dleottau/Thesis-DRL, Dribbling/mov.c and
/// Episode.m at revision e52059d) as an environment, so fsrl's learners can be compared with
/// their prototype in the world it learned in (docs/scenario-api.md, "point_field"). Not a
/// stand-in for the Simbody world: a different, kinematic model, named as such.
///
/// A point robot walks the command exactly: over each decision period dt (0.2 s, their Ts, unless
/// the scenario declares another) its position moves by its velocity (vx ahead, vy to its left,
/// in the heading at the period's start) times dt, and its heading by vtheta times dt. Per
/// period, in mov.c's order:
///   1. the ball rolls: its position moves by its speed v times dt along its direction, and
///      v becomes sqrt(v^2 - 2 F v dt) (F = 0.15 m/s^2, their Fr: PointFieldParams), or 0 where that is
///      not real;
///   2. the robot walks;
///   3. if the robot's centre is within 30 mm of the ball (PointFieldParams), the ball is pushed: its direction
///      becomes the line from the robot to it, plus direction_sd x z1 degrees; its speed
///      (10 s + speed_sd x z2) cos(d - w) s / S, at least 0, where s is the walk's speed, S =
///      0.1 m/s (their Vxrmax), d the ball's direction before the push and w the walk's
///      direction in the field at the period's start (z1, z2 standard normal).
/// Their noise (NOISE 0.1: direction_sd 4 degrees, speed_sd 6.26 mm/s) comes from the start
/// (push_noise, with its own seed); their clip of the normal draws at 10 and 25 standard
/// deviations is left out. Their walk noise and acceleration limits are the scenario's
/// (noise, actuation: docs/scenario-api.md), as their perception noise.
///
/// The field is the soccer field's (sim::FieldParams: the goal line at x = 0, the field
/// towards +x): the robot off the carpet and the ball off the lines are events, as a touch
/// (a push), the ball coming to rest and the time limit. The episode ends when the scenario's
/// terminal says so or at the time limit (event.timeout): their 1,000 s, or less where the
/// start gives `time_limit`. Metrics: touches, ball_travel (m), sim_time. No pictures, no oracle.
/// Thread safety: one per trial. Not real-time (a training environment).

#include <cstdint>
#include <string>
#include <vector>

#include "fsrl/learning/environment.h"
#include "fsrl/learning/metrics.h"
#include "fsrl/learning/rng.h"

namespace fsrl::trainer {

/// Their constants, which a scenario may change (scenario { world = { ... } }) to see what each
/// does: push_radius in [0.001, 1] m, friction in [0, 10] m/s^2.
struct PointFieldParams {
  double push_radius = 0.030;  ///< [m] mov.c's ro < 30 mm
  double friction = 0.15;      ///< [m/s^2] their Fr
};

class PointField final : public Environment, public EpisodeMetrics {
 public:
  static constexpr double kDefaultPeriod = 0.2;   ///< [s] their Ts
  static constexpr double kTimeLimit = 1000;      ///< [s] Episode.m's
  static constexpr double kSpeedScale = 0.1;      ///< [m/s] their Vxrmax
  /// `period` 0: their 0.2 s. @throws ScriptError for a period outside (0, 10] s.
  explicit PointField(double period, const PointFieldParams& params = {});

  const std::vector<OutputSpec>& outputs() const override { return outputs_; }
  void describe(RecordWriter& world) const override;
  /// start: robot {x, y, theta}, ball {x, y}, target {x, y}; optional time_limit (s, in (0,
  /// 1000]) and push_noise {direction (deg), speed (m/s), seed (an integer in [0, 2^53])}.
  /// @throws ScriptError naming a missing or unknown key; fsrl::Error for the robot off the
  /// carpet, the ball off the field, a time limit or noise out of range.
  void reset(RecordReader& start) override;
  void step(std::span<const double> command) override;
  void observe(RecordWriter& obs) const override;
  void events(RecordWriter& event) const override;
  bool ended() const override { return timeout_; }
  const EpisodeMetrics* episode_metrics() const override { return this; }

  std::vector<std::string> metric_names() const override { return {"touches", "ball_travel", "sim_time"}; }
  void metrics(std::span<double> out) const override;
  std::vector<std::string> headline_metrics() const override { return {"touches", "ball_travel"}; }

 private:
  struct Point {
    double x = 0, y = 0;
  };
  std::vector<OutputSpec> outputs_;
  double period_;
  PointFieldParams params_;
  double time_limit_ = kTimeLimit;
  double direction_sd_ = 0, speed_sd_ = 0;  // [rad], [m/s]
  Rng noise_{0};
  Point robot_, ball_, ball_start_, target_;
  double theta_ = 0;
  double ball_speed_ = 0, ball_direction_ = 0;  // [m/s], [rad] in the field
  double command_[3] = {0, 0, 0};               // the last step's, as walked [m/s, m/s, rad/s]
  double time_ = 0;
  int steps_ = 0;  // periods since the start
  int touches_ = 0;
  // The last step's events.
  bool touched_ = false, ball_at_rest_ = false, robot_off_ = false, ball_off_ = false, timeout_ = false;
};

}  // namespace fsrl::trainer
