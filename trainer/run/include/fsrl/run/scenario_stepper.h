#pragma once
/// @file
/// A scenario one step at a time, for a learner of one's own (Python's fsrl.KickEnv,
/// docs/python.md): the episode of run_episode (episode.h) turned inside out, in the same order
/// (start_episode, then per step Environment::step and end_of_step), with the action chosen by
/// the caller. The scenario's reset draws its starts from a generator seeded as a trial's is
/// (derive_seed(seed, 0)), so a seed gives the same starts as `fsrl-train train --seed`.
///
/// After every step the state reached is computed (also at an ending, where a learner may want
/// it), with the task's features.
/// Thread safety: one ScenarioStepper per thread. Not real-time.

#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "fsrl/learning/drawing.h"
#include "fsrl/learning/episode.h"
#include "fsrl/learning/metrics.h"
#include "fsrl/scenario/scenario.h"
#include "fsrl/learning/problem.h"

namespace fsrl::trainer {

class ScenarioStepper {
 public:
  /// Loads the scenario, builds its environment, binds them.
  /// @throws ScriptError (the scenario), Error (its basis plugin).
  ScenarioStepper(const std::string& scenario, std::uint64_t seed, const SandboxLimits& limits = {});
  ~ScenarioStepper();

  const ScenarioSpec& spec() const { return scenario_->spec(); }
  std::size_t state_dims() const { return state_.size(); }
  /// Per agent, how many actions it picks from (one agent over the joint actions for C-RL).
  const std::vector<std::size_t>& action_counts() const { return counts_; }
  const std::vector<std::string>& agent_names() const { return names_; }
  /// The episode's metrics: the environment's, then the scenario's (JoinedMetrics).
  std::vector<std::string> metric_names() const { return metrics_->metric_names(); }

  /// Starts an episode, first reseeding the start generator if `seed` is given; the state.
  /// @throws what the scenario or the environment throw.
  std::span<const double> reset(std::optional<std::uint64_t> seed = std::nullopt);
  struct StepResult {
    double reward = 0;        ///< the step's share of the return (the agents' mean)
    bool terminated = false;  ///< the task's terminal
    bool truncated = false;   ///< the environment's own end (its step cap) without a terminal
  };
  /// One decision interval holding the command of `actions` (one index per agent).
  /// @throws UsageError before reset or after the episode ended; Error naming an action out of
  /// range or a wrong count; what the scenario or the environment throw.
  StepResult step(std::span<const std::int64_t> actions);
  /// The state after reset() or the last step.
  std::span<const double> state() const { return state_; }
  /// The last step's reward of each agent.
  std::span<const double> rewards() const { return rewards_; }
  /// The metrics of the episode so far (metric_names() order; the scenario's from its
  /// episode_metrics). @throws ScriptError for what the script returns.
  void metrics(std::span<double> out) const { metrics_->metrics(out); }

  /// Whether the environment draws its episodes (EpisodeDrawing: the kick world and the soccer
  /// field do, top-down SVG; the Mountain Car does not).
  bool draws() const { return env_->drawing() != nullptr; }
  /// Records the episodes from the next reset on (the highlighted stretches included), so that
  /// picture() can draw them. @throws UsageError where the environment does not draw.
  void set_recording(bool on);
  /// The episode so far, top-down (SVG text, with `title`); empty before the first recorded
  /// reset. @throws UsageError where the environment does not draw.
  std::string picture(const std::string& title);

 private:
  EpisodeDrawing& drawing();
  std::unique_ptr<Scenario> scenario_;
  std::unique_ptr<Environment> env_;
  std::unique_ptr<JoinedMetrics> metrics_;
  std::vector<AgentActions> agents_;  // each agent's action-to-command map
  Rng start_rng_;
  std::vector<double> state_, rewards_, command_;
  std::vector<std::size_t> counts_;
  std::vector<std::string> names_;
  bool running_ = false;
  bool recording_ = false;
};

}  // namespace fsrl::trainer
