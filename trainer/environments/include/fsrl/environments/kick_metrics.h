#pragma once
/// @file
/// The paper's performance indexes of one in-walk kick (section 5.1), from the ball's start,
/// touch and rest positions and the target (the goal centre, on the goal line x = target x).
///
/// - psi_error [m]: the distance the ball still has to travel to the goal line, max(0, rest.x -
///   target.x); DistanceError = psi_error / (ball start.x - target.x), at most 1.
/// - alpha_error [rad]: the angle between the ball's travel (touch to rest) and the straight
///   line from the touch to the target; AngleError = alpha_error / the largest angle that still
///   scores (atan of the goal's half width over the touch's distance to the target), at most 1.
/// - goal: the ball's path crosses the goal line between the posts and the ball rests beyond.
/// A ball never touched has both errors 1 and no goal.

#include "fsrl/sim/world.h"

namespace fsrl::trainer {

struct KickMetrics {
  bool touched = false;
  bool goal = false;
  double psi_error = 0;     ///< [m]
  double alpha_error = 0;   ///< [rad]
  double distance_error = 1;
  double angle_error = 1;
};

inline constexpr double kGoalWidth = 1.5;  ///< SPL goal, inner width [m]

KickMetrics kick_metrics(const sim::Vec3d& ball_start, const sim::Outcome& outcome,
                         double target_x, double target_y);
KickMetrics no_touch_metrics(const sim::Vec3d& ball_start, double target_x, double target_y);

}  // namespace fsrl::trainer
