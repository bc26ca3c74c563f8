#pragma once
// The 3-D Mountain Car task of scripts/mountain_car_common.lua written in C++ (a Task without
// Lua): the published start, the four state variables, -1 per step until the goal.
#include <algorithm>
#include <cmath>

#include "fsrl/trainer/problem.h"
#include "fsrl/trainer/record.h"
#include "fsrl/trainer/task.h"

namespace fsrl::trainer::tasks {

class MountainCarTask final : public Task {
 public:
  void reset(Rng&, Environment& env) override {
    Record start("start");
    start.number("x", -M_PI / 6);
    start.number("vx", 0);
    start.number("y", -M_PI / 6);
    start.number("vy", 0);
    env.reset(start);
    start.finish();
  }
  void observe(const Environment& env) override {
    env.observe(obs_);
    env.events(event_);
  }
  void features(std::span<double> s) override {
    s[0] = obs_.get("x");
    s[1] = obs_.get("vx");
    s[2] = obs_.get("y");
    s[3] = obs_.get("vy");
  }
  double reward(std::span<double> per_agent) override {
    std::fill(per_agent.begin(), per_agent.end(), -1.0);
    return -1;
  }
  bool terminal() override { return event_.get("goal") != 0; }

 private:
  Record obs_{"obs"}, event_{"event"};
};

// The learning problem of scripts/mountain_car_3d.lua (D-RL), with `kernel`.
inline LearningProblem mountain_car_problem(const std::string& kernel) {
  LearningProblem p;
  using K = StateDim::Kind;
  p.state = {{"x", "", K::kContinuous, -1.2, 0.6, 9},
             {"vx", "", K::kContinuous, -0.07, 0.07, 6},
             {"y", "", K::kContinuous, -1.2, 0.6, 9},
             {"vy", "", K::kContinuous, -0.07, 0.07, 6}};
  p.basis = {kernel, 0.5, 3.0, true};
  p.actions = {{"fx", "", {-1, 0, 1}, 1.0}, {"fy", "", {-1, 0, 1}, 1.0}};
  p.learning.alpha = 0.1;
  p.learning.gamma = 0.99;
  p.learning.lambda = 0.9;
  p.learning.decay = 15;
  return p;
}

}  // namespace fsrl::trainer::tasks
