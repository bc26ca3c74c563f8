#pragma once
// A tiny environment for the episode loop's and the choosers' tests (episode_test.cc,
// choosers_test.cc).
#include <span>
#include <string>
#include <vector>

#include "fsrl/learning/environment.h"
#include "fsrl/learning/metrics.h"

namespace fsrl::trainer::testing_env {

// A world whose position counts down by the command each step; it ends itself at `limit` steps.
class Countdown final : public Environment, public EpisodeMetrics {
 public:
  explicit Countdown(std::vector<std::string>& log, int limit = 100) : log_(log), limit_(limit) {}
  const std::vector<OutputSpec>& outputs() const override { return outputs_; }
  void describe(RecordWriter&) const override {}
  void reset(RecordReader& start) override {
    left_ = start.number("left");
    steps_ = 0;
  }
  void step(std::span<const double> command) override {
    log_.push_back("step " + std::to_string(static_cast<int>(command[0])));
    left_ -= command[0];
    ++steps_;
  }
  void observe(RecordWriter& obs) const override { obs.number("left", left_); }
  void events(RecordWriter&) const override {}
  bool ended() const override { return steps_ >= limit_; }
  const EpisodeMetrics* episode_metrics() const override { return this; }
  std::vector<std::string> metric_names() const override { return {"left"}; }
  void metrics(std::span<double> out) const override { out[0] = left_; }

 private:
  std::vector<std::string>& log_;
  std::vector<OutputSpec> outputs_ = {{"push", {{"", 1.0}}}};
  double left_ = 0;
  int steps_ = 0, limit_;
};

}  // namespace fsrl::trainer::testing_env
