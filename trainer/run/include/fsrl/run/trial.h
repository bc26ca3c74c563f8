#pragma once
/// @file
/// One training trial: a scenario, a seed, Sarsa(lambda) for the scenario's episodes, with
/// atomic checkpoints at episode boundaries and resumption from them. The same scenario, seed
/// and build give the same model bit for bit, interrupted and resumed or not.
///
/// Per episode: epsilon = exp(-decay * episode / episodes) (episode counted from 0); the
/// scenario's reset draws from the trial's "start" generator, exploration from its "explore"
/// generator (both in the checkpoint). Decisions follow the scenario's timing; an episode ends
/// when terminal() says so or the environment ends it.
///
/// The model records its provenance (scenario, its hash, kernel, plugin hash, seed, planned
/// episodes, decomposition, decision, trainer, date; an intermediate model also
/// `trained_episodes`).
///
/// Errors: a script error (ScriptError) or a diverging learner stops the trial; the last
/// checkpoint stays as it was, and nothing else is written.
/// Thread safety: trials share nothing but the (immutable) plugin; run them on any threads.

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "fsrl/basis_plugin.h"
#include "fsrl/model.h"
#include "fsrl/learning/environment.h"
#include "fsrl/scenario/lua_sandbox.h"

namespace fsrl::trainer {

struct TrialOptions {
  std::string scenario;               ///< path of the scenario script
  std::uint64_t seed = 1;
  std::int64_t episodes = 0;          ///< 0: the scenario's
  std::string kernel;                 ///< empty: the scenario's
  std::string checkpoint;             ///< checkpoint file; empty: none
  std::int64_t checkpoint_every = 100;  ///< episodes between checkpoints
  bool resume = false;                ///< continue from `checkpoint` if it exists
  /// With models_every > 0: the learner's model after every `models_every` episodes (before the
  /// last) is written to `<models_prefix>-episode-<episodes, 6 digits>.h5`, as the final model is
  /// made (golden examples, provenance with `trained_episodes`), so that what the greedy policy
  /// knew at each point can be evaluated afterwards. Writing them changes nothing in training.
  /// run_trial throws Error before training if models_every > 0 and models_prefix is empty.
  std::int64_t models_every = 0;
  std::string models_prefix;
  /// A CSV log of the curve as it grows: a header `episode,` and the columns (TrialResult::
  /// columns), then one line per episode (0-based), numbers to 17 significant digits, flushed
  /// after each line, so `tail -f` and pandas read it during the run. A resumed trial writes it
  /// again from its checkpoint's curve, so it holds what an uninterrupted trial's holds. Empty:
  /// none. @throws Error (when the trial starts) if it cannot be written.
  std::string progress_csv;
  SandboxLimits limits;
  std::vector<std::string> overrides;  ///< over the scenario's declarations (Scenario::load)
  /// The scenario's hash as the run read it when it started (ScenarioSpec::hash); a trial that
  /// reads another (the script or a module it imports was edited during the run) throws Error
  /// before training. Empty: not checked.
  std::string scenario_hash;
  /// Set from another thread (Ctrl-C): the trial checkpoints at the next episode boundary and
  /// returns incomplete; a script call still running kStopSeconds later is interrupted, and the
  /// trial returns incomplete with its last checkpoint as it was.
  const std::atomic<bool>* stop = nullptr;
  /// Called after every episode with its curve row (see TrialResult::columns).
  std::function<void(std::int64_t episode, const std::vector<double>& row)> on_episode;
};

struct TrialResult {
  bool complete = false;
  /// With provenance, and as golden examples the last distinct states the trial decided on,
  /// with the Q-values and greedy actions its learner gives them at the end (complete trials).
  Model model;
  /// Curve columns: return, decisions, epsilon, then the environment's metrics.
  std::vector<std::string> columns;
  std::vector<std::vector<double>> curve;  ///< one row per episode run so far
  /// The environment's ranking and headline metrics (Environment::score_metrics, ...).
  std::vector<std::string> score_metrics, headline_metrics;
  std::string success_metric;  ///< Environment::success_metric ("" if none)
  std::string summary;         ///< the scenario's summary line (ScenarioSpec::summary)
  std::int64_t episodes = 0;               ///< planned
  /// Where the time went in this process (not counting episodes before a resume).
  double seconds_sim = 0, seconds_lua = 0, seconds_learning = 0, seconds_total = 0;
  std::int64_t decisions = 0;
};

/// @throws ScriptError (the scenario), Error (the plugin, divergence, a checkpoint that does not
/// fit).
TrialResult run_trial(const TrialOptions& options);

/// The curve columns of a trial: return, decisions, epsilon, then its episodes' metrics (the
/// environment's and the scenario's, JoinedMetrics).
std::vector<std::string> curve_columns(const EpisodeMetrics& metrics);

}  // namespace fsrl::trainer
