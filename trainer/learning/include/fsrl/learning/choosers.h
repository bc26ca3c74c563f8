#pragma once
/// @file
/// The deciders of run_episode (episode.h): Sarsa(lambda) while training, the runtime's greedy
/// decide() on a model while evaluating, and a uniformly random policy as the baseline.
/// Thread safety: one chooser per episode loop. Not real-time (the trainer's).

#include <memory>
#include <vector>

#include "fsrl/policy.h"
#include "fsrl/learning/environment.h"
#include "fsrl/learning/episode.h"
#include "fsrl/learning/problem.h"
#include "fsrl/learning/rng.h"
#include "fsrl/learning/sarsa.h"

namespace fsrl::trainer {

/// Learns while it decides: epsilon-greedy or softmax choices from `explore`, as the learner's
/// parameters select, one Sarsa(lambda) update per step (sarsa.h), one reward per agent. At an ending it bootstraps from the state reached
/// (choosing its next actions, which draws from `explore`) where the learner's parameters say
/// so (LearningParams::bootstrap_at_terminal, bootstrap_at_cap).
class SarsaChooser final : public Chooser {
 public:
  SarsaChooser(Learner& learner, Rng& explore)
      : learner_(learner), explore_(explore), cur_(learner.make_step()), next_(learner.make_step()) {}
  /// The exploration of the episodes from now on: epsilon-greedy's rate, or softmax's
  /// temperature (LearningParams::selection).
  void set_exploration(double value) { exploration_ = value; }
  std::size_t num_rewards() const override { return learner_.num_agents(); }
  bool wants_state(Ending ending) const override;
  void begin(std::span<const double> state, std::span<double> command) override;
  void next(std::span<const double> rewards, std::span<const double> state, Ending ending,
            std::span<double> command) override;

 private:
  Learner& learner_;
  Rng& explore_;
  void choose(Learner::Step& step);
  double exploration_ = 0;
  Learner::Step cur_, next_;
};

/// Decides as a robot does: fsrl::decide on a loaded policy, greedily; each decision's latency
/// (features, Q-values, argmax) is kept.
class PolicyChooser final : public Chooser {
 public:
  /// Maps each agent output of the model to the environment's command it sets, by name and
  /// unit. @throws Error if an output or unit is unknown to `env`, or a command is not set.
  PolicyChooser(std::shared_ptr<const Policy> policy, const Environment& env);
  void begin(std::span<const double> state, std::span<double> command) override;
  void next(std::span<const double> rewards, std::span<const double> state, Ending ending,
            std::span<double> command) override;
  /// Nanoseconds per decision, in order.
  const std::vector<double>& latencies_ns() const { return latency_; }

 private:
  void decide_into(std::span<const double> state, std::span<double> command);
  struct OutputMap {
    std::size_t agent, output, command;
    double to_si;
  };
  std::shared_ptr<const Policy> policy_;
  Workspace ws_;
  std::vector<OutputMap> outputs_;
  std::vector<double> latency_;
};

/// A uniformly random value of each action dimension at every decision.
class RandomChooser final : public Chooser {
 public:
  /// `actions` in the environment's output order, their to_si factors set.
  RandomChooser(std::vector<ActionDim> actions, Rng& rng) : actions_(std::move(actions)), rng_(rng) {}
  void begin(std::span<const double> state, std::span<double> command) override;
  void next(std::span<const double> rewards, std::span<const double> state, Ending ending,
            std::span<double> command) override;

 private:
  std::vector<ActionDim> actions_;
  Rng& rng_;
};

}  // namespace fsrl::trainer
