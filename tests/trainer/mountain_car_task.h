#pragma once
// The 3-D Mountain Car task of scripts/mountain_car_3d.lua written in C++ (a Task without Lua):
// the published start, the four state variables, one reward per axis agent (-1 until its own
// axis is past 0.5).
#include <cmath>

#include "fsrl/learning/problem.h"
#include "fsrl/learning/record.h"
#include "fsrl/learning/task.h"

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
  void state(std::span<double> s) override {
    s[0] = obs_.get("x");
    s[1] = obs_.get("vx");
    s[2] = obs_.get("y");
    s[3] = obs_.get("vy");
  }
  double reward(std::span<double> per_agent) override {
    const double fx = obs_.get("x") >= 0.5 ? 0 : -1, fy = obs_.get("y") >= 0.5 ? 0 : -1;
    const double mean = (fx + fy) / 2;
    if (per_agent.size() == 2) {
      per_agent[0] = fx;
      per_agent[1] = fy;
    } else {
      per_agent[0] = mean;
    }
    return mean;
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
  p.actions = {{"fx", "", {-1, 0, 1}, 1.0, {}}, {"fy", "", {-1, 0, 1}, 1.0, {}}};
  LearningParams& l = p.learning;  // the authors' (scripts/mountain_car_common.lua)
  l.alpha = 0.2;
  l.gamma = 0.99;
  l.lambda = 0.95;
  l.exploration = LearningParams::Exploration::kGeometric;
  l.epsilon = 0.06;
  l.epsilon_factor = 0.99;
  l.traces = LearningParams::Traces::kAccumulating;
  l.trace_features = LearningParams::TraceFeatures::kUnnormalised;
  l.bootstrap_at_terminal = true;
  l.bootstrap_at_cap = true;
  l.random_greedy_ties = true;
  l.episodes = 300;
  return p;
}

}  // namespace fsrl::trainer::tasks
