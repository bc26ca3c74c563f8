#pragma once
/// @file
/// The one episode loop, for training and evaluation alike: a task (task.h) starts the episode
/// in an environment and turns its observations into states and rewards; a Chooser decides.
/// Training passes a SarsaChooser (choosers.h), evaluation a PolicyChooser (the runtime's
/// decide) or a RandomChooser. Per episode:
///
///     task.reset, task.observe, task.features -> state;  chooser.begin(state) -> command
///     repeat: env.step(command); task.observe; r = task.reward;
///             done = task.terminal or env.ended; unless done, task.features -> state;
///             chooser.next(r, state, done) -> command;  until done
///
/// Thread safety: one call per task, environment and chooser at a time. Not real-time.

#include <cstdint>
#include <functional>
#include <span>

#include "fsrl/trainer/environment.h"
#include "fsrl/trainer/rng.h"
#include "fsrl/trainer/task.h"

namespace fsrl::trainer {

/// Who decides.
class Chooser {
 public:
  virtual ~Chooser() = default;
  /// The first decision of an episode, for `state`: writes `command` (SI units, in the
  /// environment's output order).
  virtual void begin(std::span<const double> state, std::span<double> command) = 0;
  /// After a step that gave `reward`: `state` is the state reached; at a terminal (`terminal`)
  /// it is stale and no command is written.
  virtual void next(double reward, std::span<const double> state, bool terminal,
                    std::span<double> command) = 0;
};

/// Wall-clock seconds per part, accumulated over episodes.
struct EpisodeTimes {
  double task = 0;         ///< reset, observe, features, reward, terminal (the Lua scenario)
  double environment = 0;  ///< step (the simulator)
  double chooser = 0;      ///< decisions and learning updates
};

struct EpisodeHooks {
  EpisodeTimes* times = nullptr;  ///< if set, the parts are timed (two clock reads each)
  /// Called with every state a decision is made for.
  std::function<void(std::span<const double> state)> on_state;
};

struct EpisodeResult {
  double ret = 0;  ///< the sum of the rewards
  std::int64_t decisions = 0;
};

/// Runs one episode from a start `task.reset` draws from `start_rng`. `num_dims` is the state's
/// size. @throws what the task, the environment or the chooser throw.
EpisodeResult run_episode(Task& task, Environment& env, Chooser& chooser, Rng& start_rng,
                          std::size_t num_dims, const EpisodeHooks& hooks = {});

}  // namespace fsrl::trainer
