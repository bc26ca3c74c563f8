// The legs: Simbody's leg bodies join the torso to the feet with the NAO's segment lengths, the
// knees bend forward and never straighten within the gait's limits, and the prescribed
// derivatives are the derivatives of the prescribed poses.
#include "fsrl/sim/leg_kinematics.h"

#include <gtest/gtest.h>

#include <cmath>

#include "fsrl/sim/world.h"

namespace fsrl::sim {
namespace {

struct V {
  double x, y, z;
};
V operator+(V a, V b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
V operator-(V a, V b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
double dot(V a, V b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
double norm(V a) { return std::sqrt(dot(a, a)); }

// A point given in a body's frame, in the ground frame.
V point(const BodyFrame& f, V local) {
  const auto& R = f.rotation;
  return V{f.origin.x, f.origin.y, f.origin.z} +
         V{R[0] * local.x + R[1] * local.y + R[2] * local.z,
           R[3] * local.x + R[4] * local.y + R[5] * local.z,
           R[6] * local.x + R[7] * local.y + R[8] * local.z};
}
V axis(const BodyFrame& f, int i) { return {f.rotation[i], f.rotation[3 + i], f.rotation[6 + i]}; }

void expect_near(V a, V b, double tol, const std::string& what) {
  EXPECT_LT(norm(a - b), tol) << what << ": (" << a.x << ", " << a.y << ", " << a.z << ") vs ("
                              << b.x << ", " << b.y << ", " << b.z << ")";
}

void expect_joined(const RobotFrames& f) {
  const LegGeometry g;
  for (const bool left : {true, false}) {
    SCOPED_TRACE(left ? "left leg" : "right leg");
    const BodyFrame& thigh = left ? f.left_thigh : f.right_thigh;
    const BodyFrame& tibia = left ? f.left_tibia : f.right_tibia;
    const BodyFrame& foot = left ? f.left_foot : f.right_foot;
    const V hip = point(f.torso, {0, left ? g.hip_offset_y : -g.hip_offset_y, g.hip_offset_z});
    const V ankle = point(foot, {-g.ankle_back, 0, g.ankle_height - 0.015});
    expect_near(point(thigh, {0, 0, 0}), hip, 1e-9, "thigh at the hip");
    expect_near(point(thigh, {0, 0, -g.thigh}), point(tibia, {0, 0, 0}), 1e-9, "knee");
    expect_near(point(tibia, {0, 0, -g.tibia}), ankle, 1e-9, "tibia at the ankle");
    // The knee in front of the hip-ankle line, along the foot's heading.
    const V knee = point(tibia, {0, 0, 0});
    const V mid = point(thigh, {0, 0, 0}) + point(tibia, {0, 0, -g.tibia});
    EXPECT_GT(dot(knee - V{mid.x / 2, mid.y / 2, mid.z / 2}, axis(foot, 0)), 0.01);
    // The segments share the knee's axis, which points to the robot's left.
    EXPECT_NEAR(dot(axis(thigh, 1), axis(tibia, 1)), 1.0, 1e-9);
    EXPECT_GT(dot(axis(thigh, 1), axis(foot, 1)), 0.9);
  }
}

TEST(LegKinematicsTest, SimbodysLegBodiesJoinTheTorsoToTheFeet) {
  World world;
  world.reset({{5.0, 1.0, 0.7}, 1.5, 0.0, 0.0, 0.0});
  expect_joined(world.robot_frames());
  // Forward, sideways, turning, backward, at and beyond the limits (clipped).
  for (const WalkCommand c : {WalkCommand{0.12, 0, 0}, WalkCommand{0.2, 0.1, 1.0},
                              WalkCommand{0, -0.05, -0.5}, WalkCommand{-0.08, 0.05, 0.5}}) {
    for (int i = 0; i < 5; ++i) {
      world.step(c);
      expect_joined(world.robot_frames());
    }
  }
}

// The walk engine through many phases at its limits, sampled within each phase.
template <typename Check>
void over_gaits(Check check) {
  const WalkParams params;
  for (const WalkCommand c :
       {WalkCommand{0.12, 0, 0}, WalkCommand{-0.08, 0, 0}, WalkCommand{0.12, 0.05, 0.5},
        WalkCommand{0.12, -0.05, -0.5}, WalkCommand{-0.08, 0.05, -0.5}, WalkCommand{0, 0.05, 0},
        WalkCommand{0, 0, 0.5}}) {
    WalkEngine walk(params, {1.0, 2.0, -0.3});
    for (int phase = 0; phase < 8; ++phase) {
      walk.begin_phase(c);
      for (double t = 0.0; t <= params.half_step; t += params.half_step / 25) check(walk, t);
    }
  }
}

TEST(LegKinematicsTest, TheKneesStayBentWithinTheGaitsLimits) {
  const LegGeometry g;
  double most = 0;
  over_gaits([&](const WalkEngine& walk, double t) {
    for (const Foot side : {Foot::kLeft, Foot::kRight}) {
      const LegMotion m = leg_motion(walk.body(t), 0.30, walk.foot(side, t), side);
      // The hip-ankle distance from the knee angle between the segments' z axes (x-y-z angles).
      const V hip{m.thigh.q[3], m.thigh.q[4], m.thigh.q[5]},
          knee{m.tibia.q[3], m.tibia.q[4], m.tibia.q[5]};
      EXPECT_NEAR(norm(hip - knee), g.thigh, 1e-12);
      const FootState f = walk.foot(side, t);
      const double c = std::cos(f.pose.theta), s = std::sin(f.pose.theta);
      const V ankle{f.pose.x - g.ankle_back * c, f.pose.y - g.ankle_back * s, f.z + g.ankle_height};
      EXPECT_NEAR(norm(knee - ankle), g.tibia, 1e-12);
      most = std::max(most, norm(hip - ankle));
    }
  });
  EXPECT_LT(most, g.thigh + g.tibia - 0.005) << "a leg nearly straight: " << most;
}

TEST(LegKinematicsTest, PrescribedDerivativesMatchFiniteDifferences) {
  const double h = 1e-5;
  over_gaits([&](const WalkEngine& walk, double t) {
    if (t < h || t > walk.params().half_step - h) return;
    for (const Foot side : {Foot::kLeft, Foot::kRight}) {
      auto at = [&](double tt) {
        return leg_motion(walk.body(tt), 0.30, walk.foot(side, tt), side);
      };
      const LegMotion m = at(t - h), c = at(t), p = at(t + h);
      for (const auto seg : {&LegMotion::thigh, &LegMotion::tibia}) {
        for (int i = 0; i < 6; ++i) {
          EXPECT_NEAR((c.*seg).qdot[i], ((p.*seg).q[i] - (m.*seg).q[i]) / (2 * h), 1e-6) << i;
          EXPECT_NEAR((c.*seg).qdotdot[i], ((p.*seg).qdot[i] - (m.*seg).qdot[i]) / (2 * h), 1e-4)
              << i;
        }
      }
    }
  });
}

}  // namespace
}  // namespace fsrl::sim
