#pragma once
/// @file
/// The 3-D Mountain Car of Leottau, Ruiz-del-Solar and Babuska (2018), the trainer's second
/// built-in environment, for validating the learner against published results. A car on the
/// surface z = sin(3x) + sin(3y) pushes along x and y: outputs fx and fy (unitless, the pushes
/// -1, 0, 1; a diagonal push is scaled to 0.707 per axis). Per axis and step:
///   v += 0.001 F - 0.0025 cos(3 p); v *= 0.999; v clipped to [-0.07, 0.07]; p += v;
///   p clipped to [-1.2, 0.6], and v = 0 at either bound.
/// The goal is x >= 0.5 and y >= 0.5; an episode ends there or after 5,000 steps.

#include "fsrl/learning/environment.h"
#include "fsrl/learning/metrics.h"

namespace fsrl::trainer {

class MountainCar3D final : public Environment, public EpisodeMetrics {
 public:
  static constexpr int kStepLimit = 5000;
  MountainCar3D();
  const std::vector<OutputSpec>& outputs() const override { return outputs_; }
  void describe(RecordWriter& world) const override;
  void reset(RecordReader& start) override;
  void step(std::span<const double> command) override;
  void observe(RecordWriter& obs) const override;
  void events(RecordWriter& event) const override;
  bool ended() const override { return at_goal() || steps_ >= kStepLimit; }
  const EpisodeMetrics* episode_metrics() const override { return this; }
  std::vector<std::string> metric_names() const override;
  void metrics(std::span<double> out) const override;

  bool at_goal() const { return x_ >= 0.5 && y_ >= 0.5; }

 private:
  std::vector<OutputSpec> outputs_;
  double x_ = 0, y_ = 0, vx_ = 0, vy_ = 0;
  int steps_ = 0;
};

}  // namespace fsrl::trainer
