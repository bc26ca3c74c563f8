#pragma once
/// @file
/// The one episode loop, for training and evaluation alike: a task (task.h) starts the episode
/// in an environment and turns its observations into states and rewards; a Chooser decides.
/// Training passes a SarsaChooser (choosers.h), evaluation a PolicyChooser (the runtime's
/// decide) or a RandomChooser. Per episode:
///
///     task.reset, task.observe, task.state -> state;  chooser.begin(state) -> command
///     repeat: env.step(command); task.observe; r = task.reward (one per agent);
///             ending = task.terminal ? terminal : env.ended ? step cap : none;
///             if no ending, or chooser.wants_state(ending): task.state -> state;
///             chooser.next(r, state, ending) -> command;  until an ending
///
/// Thread safety: one call per task, environment and chooser at a time. Not real-time.

#include <cstdint>
#include <functional>
#include <span>

#include "fsrl/learning/environment.h"
#include "fsrl/learning/rng.h"
#include "fsrl/learning/task.h"

namespace fsrl::trainer {

/// How a step ended its episode, if it did: the task's terminal (a goal, a fall), or the
/// environment's own end while the task's terminal is false (its step cap or time limit, the
/// Mountain Car's 5,000 steps: the state itself is not terminal).
enum class Ending { kNone, kTerminal, kStepCap };

/// Who decides.
class Chooser {
 public:
  virtual ~Chooser() = default;
  /// Rewards per step: one per learning agent (1 for a chooser that does not learn).
  virtual std::size_t num_rewards() const { return 1; }
  /// Whether next() needs the state reached at this ending (to bootstrap from it).
  virtual bool wants_state(Ending) const { return false; }
  /// The first decision of an episode, for `state`: writes `command` (SI units, in the
  /// environment's output order).
  virtual void begin(std::span<const double> state, std::span<double> command) = 0;
  /// After a step that gave `rewards` (num_rewards() values): `state` is the state reached
  /// (stale at an ending unless wants_state(ending)); at an ending no command is written.
  virtual void next(std::span<const double> rewards, std::span<const double> state, Ending ending,
                    std::span<double> command) = 0;
};

/// Wall-clock seconds per part, accumulated over episodes.
struct EpisodeTimes {
  double task = 0;         ///< reset, observe, state, reward, terminal (the Lua scenario)
  double environment = 0;  ///< step (the simulator)
  double chooser = 0;      ///< decisions and learning updates
};

struct EpisodeHooks {
  EpisodeTimes* times = nullptr;  ///< if set, the parts are timed (two clock reads each)
  /// Called with every state a decision is made for.
  std::function<void(std::span<const double> state)> on_state;
  /// Called after every step, once the task has observed it and said whether it ended.
  std::function<void()> after_step;
};

struct EpisodeResult {
  double ret = 0;  ///< the sum of the rewards (of their mean over agents, Task::reward)
  std::int64_t decisions = 0;
};

/// The start of an episode: the task resets `env` with a start drawn from `start_rng`, observes
/// it, and writes the first state.
void start_episode(Task& task, Environment& env, Rng& start_rng, std::span<double> state);
/// What follows env.step: the task observes, writes one reward per agent into `rewards` and
/// says whether the episode ended; returns the ending and sets `reward` to the step's share of
/// the return. The caller asks for the state reached (task.state) if it needs it.
Ending end_of_step(Task& task, const Environment& env, std::span<double> rewards, double& reward);

/// Runs one episode from a start `task.reset` draws from `start_rng`. `num_dims` is the state's
/// size. @throws what the task, the environment or the chooser throw.
EpisodeResult run_episode(Task& task, Environment& env, Chooser& chooser, Rng& start_rng,
                          std::size_t num_dims, const EpisodeHooks& hooks = {});

}  // namespace fsrl::trainer
