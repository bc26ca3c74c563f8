// The 3-D Mountain Car's published dynamics (fsrl/environments/mountain_car_3d.h), through plain
// records: no Lua.
#include "fsrl/environments/mountain_car_3d.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace fsrl::trainer {
namespace {

void start_at(MountainCar3D& car, double x, double y) {
  Record start("start");
  start.number("x", x);
  start.number("vx", 0);
  start.number("y", y);
  start.number("vy", 0);
  car.reset(start);
  start.finish();
}

TEST(MountainCar3DTest, DynamicsOfThePaper) {
  MountainCar3D car;
  // Through the published equations: one push along x from rest at the start.
  start_at(car, -M_PI / 6, -M_PI / 6);
  car.step(std::vector<double>{1, 0});
  const double v = (0.001 - 0.0025 * std::cos(3 * -M_PI / 6)) * 0.999;
  const double vy = (-0.0025 * std::cos(3 * -M_PI / 6)) * 0.999;
  double out[2];
  car.metrics(out);
  EXPECT_EQ(out[0], 1);  // steps
  Record obs("obs");
  car.observe(obs);
  EXPECT_NEAR(obs.get("vx"), v, 1e-15);
  EXPECT_NEAR(obs.get("vy"), vy, 1e-15);
  EXPECT_NEAR(obs.get("x"), -M_PI / 6 + v, 1e-15);
  EXPECT_EQ(obs.get("at_goal"), 0);
  // A diagonal push is 0.707 per axis.
  MountainCar3D d;
  start_at(d, 0, 0);
  d.step(std::vector<double>{1, 1});
  Record o2("obs");
  d.observe(o2);
  EXPECT_NEAR(o2.get("vx"), (0.001 * 0.707 - 0.0025) * 0.999, 1e-15);
}

TEST(MountainCar3DTest, StartsOutsideTheWorldAreRefused) {
  MountainCar3D car;
  Record start("start");
  start.number("x", 0.7);
  start.number("vx", 0);
  start.number("y", 0);
  start.number("vy", 0);
  EXPECT_THROW(car.reset(start), Error);
  Record missing("start");
  missing.number("x", 0);
  try {
    car.reset(missing);
    ADD_FAILURE() << "a start without vx was accepted";
  } catch (const ScriptError& e) {
    EXPECT_THAT(e.what(), ::testing::HasSubstr("start.vx: missing"));
  }
}

}  // namespace
}  // namespace fsrl::trainer
