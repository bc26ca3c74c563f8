#include "fsrl/sim/leg_kinematics.h"

#include <algorithm>

#include "jet.h"

namespace fsrl::sim {
namespace {

// A planar pose with its derivatives, lifted to jets.
struct PoseJ {
  Jet x, y, theta;
};

PoseJ pose_jet(const FootState& s) {
  return {{s.pose.x, s.velocity.vx, s.acceleration.vx},
          {s.pose.y, s.velocity.vy, s.acceleration.vy},
          {s.pose.theta, s.velocity.omega, s.acceleration.omega}};
}

// The point (forward, left) of a planar frame, at height z.
Vec3J point_of(const PoseJ& p, double forward, double left, const Jet& z) {
  const Jet c = cos(p.theta), s = sin(p.theta);
  return {p.x + forward * c - left * s, p.y + forward * s + left * c, z};
}

// q of the frame with axes x, y, z (unit, right-handed) at `origin`: body-fixed x-y-z angles
// (R = Rx(a) Ry(b) Rz(c)), the last one on the branch nearest `yaw`.
SegmentMotion segment(const Vec3J& x, const Vec3J& y, const Vec3J& z, const Vec3J& origin,
                      double yaw) {
  // Columns of R are the axes: R02 = z[0], R12 = z[1], R22 = z[2], R01 = y[0], R00 = x[0].
  const Jet b = asin(z[0]);
  const Jet a = atan2(-z[1], z[2], 0.0);
  const Jet c = atan2(-y[0], x[0], yaw);
  SegmentMotion m;
  const std::array<Jet, 6> q{a, b, c, origin[0], origin[1], origin[2]};
  for (int i = 0; i < 6; ++i) {
    m.q[i] = q[i].v;
    m.qdot[i] = q[i].d;
    m.qdotdot[i] = q[i].dd;
  }
  return m;
}

}  // namespace

LegMotion leg_motion(const FootState& torso, double torso_height, const FootState& foot, Foot side,
                     const LegGeometry& g) {
  const PoseJ body = pose_jet(torso), sole = pose_jet(foot);
  const double left = side == Foot::kLeft ? g.hip_offset_y : -g.hip_offset_y;
  const Vec3J hip = point_of(body, 0.0, left, constant(torso_height + g.hip_offset_z));
  const Vec3J ankle =
      point_of(sole, -g.ankle_back, 0.0, Jet{foot.z, foot.vz, foot.az} + constant(g.ankle_height));
  const Vec3J heading{cos(sole.theta), sin(sole.theta), constant(0)};
  // Along the ankle-to-hip line, the knee's foot point lies `along` above the ankle; the knee
  // stands `out` in front of the line (law of cosines).
  const Vec3J up = hip - ankle;
  const Jet length = norm(up);
  const Vec3J line = unit(up);
  const Jet along =
      (length * length + constant(g.tibia * g.tibia - g.thigh * g.thigh)) / (2.0 * length);
  const Jet out2 = constant(g.tibia * g.tibia) - along * along;
  const Jet out = out2.v > 1e-6 ? sqrt(out2) : constant(1e-3);
  const Vec3J front = unit(heading - dot(heading, line) * line);
  const Vec3J knee = ankle + along * line + out * front;
  const Vec3J axis = cross(line, front);  // the knee's axis, to the left
  const Vec3J thigh_z = unit(hip - knee), tibia_z = unit(knee - ankle);
  return {segment(cross(axis, thigh_z), axis, thigh_z, hip, foot.pose.theta),
          segment(cross(axis, tibia_z), axis, tibia_z, knee, foot.pose.theta)};
}

}  // namespace fsrl::sim
