#include "fsrl/environments/kick_metrics.h"

#include <algorithm>
#include <cmath>

namespace fsrl::trainer {

KickMetrics no_touch_metrics(const sim::Vec3d& ball_start, double target_x, double) {
  KickMetrics m;
  m.psi_error = std::max(0.0, ball_start.x - target_x);
  return m;
}

KickMetrics kick_metrics(const sim::Vec3d& ball_start, const sim::Outcome& o, double target_x,
                         double target_y) {
  KickMetrics m;
  m.touched = true;
  const sim::Vec3d& p = o.touch_position;
  const sim::Vec3d& r = o.rest_position;
  m.psi_error = std::max(0.0, r.x - target_x);
  const double initial = std::max(1e-9, ball_start.x - target_x);
  m.distance_error = std::min(1.0, m.psi_error / initial);
  const double to_target = std::atan2(target_y - p.y, target_x - p.x);
  m.alpha_error = std::abs(std::remainder(o.direction - to_target, 2 * M_PI));
  if (o.distance < 1e-6) m.alpha_error = M_PI;  // a touch that did not move the ball aims nowhere
  const double reach = std::hypot(target_x - p.x, target_y - p.y);
  const double max_angle = std::atan2(kGoalWidth / 2, std::max(1e-9, reach));
  m.angle_error = std::min(1.0, m.alpha_error / max_angle);
  // Crossing of the goal line on the straight path from touch to rest.
  if (p.x > target_x && r.x < target_x) {
    const double s = (p.x - target_x) / (p.x - r.x);
    const double y = p.y + s * (r.y - p.y);
    m.goal = std::abs(y - target_y) < kGoalWidth / 2;
  }
  return m;
}

}  // namespace fsrl::trainer
