#pragma once
// A start record for the field worlds (inwalk_kick, soccer_field, point_field): the robot, ball
// and target their reset reads, for the tests that drive them from C++ (kick_environment_test.cc,
// kick_oracle_test.cc, point_field_test.cc, environment_test.cc).
#include "fsrl/learning/record.h"
#include "fsrl/sim/walk_engine.h"

namespace fsrl::trainer::testing_env {

struct Point2 {
  double x = 0, y = 0;
};

// Writes robot {x, y, theta}, ball {x, y} and target {x, y} into `start`.
inline void write_field_start(Record& start, const sim::Pose2& robot, const Point2& ball, const Point2& target) {
  Record& r = start.child("robot");
  r.number("x", robot.x);
  r.number("y", robot.y);
  r.number("theta", robot.theta);
  Record& b = start.child("ball");
  b.number("x", ball.x);
  b.number("y", ball.y);
  Record& t = start.child("target");
  t.number("x", target.x);
  t.number("y", target.y);
}

}  // namespace fsrl::trainer::testing_env
