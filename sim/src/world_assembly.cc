// The multibody systems: the free ball, gravity and the ball's contact force, with the robot's
// bodies on prescribed Bushings (the biped) or without them (the fast path's ball alone); or the
// fast path's ball by its own equations (ball_ode.h).
#include <cmath>

#include "world_impl.h"

namespace fsrl::sim {

// The robot's bodies, each on a Bushing prescribed from the walk.
void Multibody::add_robot(const World::Impl& world) {
  // The robot is kinematic: its masses do not matter to the ball; the NAO's, as uniform boxes
  // (torso 100 x 120 x 190 mm, feet their collision boxes) and rods (the leg segments, their
  // centres halfway down).
  const LegGeometry legs;
  const SimTK::Body::Rigid torso_body(
      SimTK::MassProperties(1.05, Vec3(0), SimTK::UnitInertia::brick(kTorsoHalf[0], kTorsoHalf[1], kTorsoHalf[2])));
  const SimTK::Body::Rigid foot_body(SimTK::MassProperties(
      0.172, Vec3(0), SimTK::UnitInertia::brick(kFootHalf[0], kFootHalf[1], kFootHalf[2])));
  auto segment_body = [](double mass, double length) {
    const Vec3 centre(0, 0, -length / 2);
    return SimTK::Body::Rigid(SimTK::MassProperties(
        mass, centre,
        SimTK::UnitInertia::cylinderAlongZ(kSegmentRadius, length / 2).shiftFromCentroid(-centre)));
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
    SimTK::Motion::Custom(robot[i], new_walk_motion(&world, i));
  }
}

Multibody::Multibody(const World::Impl& world, const BallParams& b, bool whole_robot) {
  SimTK::Body::Rigid ball_body(SimTK::MassProperties(
      b.mass, Vec3(0), SimTK::UnitInertia(b.inertia_factor * b.radius * b.radius)));
  ball = SimTK::MobilizedBody::Free(matter.Ground(), SimTK::Transform(), ball_body,
                                    SimTK::Transform());
  if (whole_robot) add_robot(world);
  SimTK::Force::Gravity(forces, matter, -SimTK::ZAxis, kGravity);
  SimTK::Force::Custom(forces, new_ball_contact(&world, this, b));
  system.realizeTopology();
}

World::Impl::Impl(const WorldParams& p)
    : biped(*this, p.ball, true),
      ball_alone(*this, p.ball, false),
      system(p.fast_path ? ball_alone.system : biped.system),
      ball(p.fast_path ? ball_alone.ball : biped.ball),
      integrator(system),
      fresh_state(system.getDefaultState()),
      frames_state(biped.system.getDefaultState()) {
  biped.system.realizeModel(frames_state);
  integrator.setAccuracy(p.accuracy);
  // Never step past a report time and interpolate back: trial states beyond a phase's end would
  // see the feet where the next phase has not put them, and register touches that never happen.
  // (BallOde::advance_to never does either.)
  integrator.setAllowInterpolation(false);
  fresh_state.setTime(0);
  system.realizeModel(fresh_state);
  if (p.fast_path && p.ball_integrator == WorldParams::BallIntegrator::kOwnEquations) {
    ode.emplace(*this, p.ball, p.accuracy);
  }
  const BallParams& b = p.ball;
  ball_radius = b.radius;
  // Hertz: m g = k d^1.5.
  rest_height = b.radius - std::pow(b.mass * kGravity / b.stiffness, 2.0 / 3.0);
}

}  // namespace fsrl::sim
