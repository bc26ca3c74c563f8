#pragma once
/// @file
/// The NAO's legs from the walk engine's torso and feet: inverse kinematics of a thigh and a
/// tibia between the hip and the ankle, with exact first and second time derivatives, so that
/// the world can prescribe the leg bodies' motion as it does the torso's and the feet's.
///
/// Geometry (NAO, B-Human's SimRobot scene): the hips 50 mm left and right of the torso origin
/// and 85 mm below it; thigh 100 mm; tibia 102.9 mm; the ankle 45.19 mm above the sole and 20 mm
/// behind the centre of the foot box. The knee bends forward, in the plane through the hip and
/// the ankle that holds the foot's heading. A gait that would stretch a leg beyond its reach
/// (not possible within the walk engine's default limits: tested) keeps the knee 1 mm off the
/// straight line.
///
/// Thread safety: pure functions.

#include <array>

#include "fsrl/sim/walk_engine.h"

namespace fsrl::sim {

struct LegGeometry {
  double hip_offset_y = 0.050, hip_offset_z = -0.085;  ///< from the torso origin [m]
  double thigh = 0.100, tibia = 0.1029;
  double ankle_height = 0.04519;  ///< above the sole
  double ankle_back = 0.020;      ///< behind the foot box's centre
};

/// A leg segment's frame as a Simbody Bushing prescribes it: q = rotations about x, then the new
/// y, then the new z (body-fixed), then the origin's x, y, z in the ground frame; the segment's
/// z axis points from its lower end to its upper end, y is the knee's axis (to the robot's
/// left), the origin at the upper joint (hip for the thigh, knee for the tibia).
struct SegmentMotion {
  std::array<double, 6> q{}, qdot{}, qdotdot{};
};

struct LegMotion {
  SegmentMotion thigh, tibia;
};

/// `torso`: the walk engine's body state (pose, velocity, acceleration), its origin
/// `torso_height` above the ground; `foot`: that leg's foot state; `side`: which leg.
LegMotion leg_motion(const FootState& torso, double torso_height, const FootState& foot, Foot side,
                     const LegGeometry& geometry = {});

}  // namespace fsrl::sim
