#pragma once
/// @file
/// A task: what turns an environment into a learning problem's episodes. It starts episodes,
/// reads the environment's observations and says what the agents see (the state),
/// what they get (the reward) and when an episode ends. The Lua scenario is one (scenario.h);
/// a C++ class is another. Call order per episode (run_episode, episode.h): reset, observe,
/// state; then per step actuate (the chooser's command), observe, reward, terminal, and state
/// unless it ended (or it ended and the chooser bootstraps from the last state,
/// Chooser::wants_state).
/// Thread safety: one Task per thread. Not real-time.

#include <span>

#include "fsrl/learning/environment.h"
#include "fsrl/learning/metrics.h"
#include "fsrl/learning/rng.h"

namespace fsrl::trainer {

class Task {
 public:
  virtual ~Task() = default;
  /// Starts an episode in `env` (Environment::reset with a start drawn from `rng`).
  virtual void reset(Rng& rng, Environment& env) = 0;
  /// Takes in the environment's observation and events: after reset and after every step.
  virtual void observe(const Environment& env) = 0;
  /// One value per state dimension, finite, discrete ones integers in range.
  virtual void state(std::span<double> state) = 0;
  /// The reward of the step: one finite value per learning agent in `per_agent` (the same
  /// value in each when all agents share the reward, as in the paper), and returns its share of
  /// the episode's return (that value; the agents' mean when they differ).
  virtual double reward(std::span<double> per_agent) = 0;
  virtual bool terminal() = 0;
  /// The command as the world gets it: after the chooser, before Environment::step, a task may
  /// perturb or limit it in place (actuator noise, acceleration limits the world does not model).
  /// Default: unchanged.
  virtual void actuate(std::span<double> command) { (void)command; }
  /// The metrics the task itself reports per episode, after the environment's (JoinedMetrics,
  /// metrics.h); nullptr: none. Its score, headline and success metrics, where it names any,
  /// replace the environment's.
  virtual const EpisodeMetrics* episode_metrics() const { return nullptr; }
};

}  // namespace fsrl::trainer
