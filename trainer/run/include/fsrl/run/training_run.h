#pragma once
/// @file
/// A training run: N independent trials of one scenario on a pool of threads, each with its own
/// seed (seed + trial index) and checkpoint, and the run's outputs in one folder:
///   trial-01.h5 ...   the model of each trial (the runtime's format)
///   model.h5          the best trial's model: with validation (the default of the command
///                     line), the trial whose model does best greedily through the runtime on
///                     validation starts (seeded apart from training and from held-out
///                     evaluations): the highest rate of the environment's success metric (the
///                     kick: goals), then the lowest sum of its score metrics; without,
///                     best_trial on the training curves
///   curves.h5         every trial's learning curves (curves.h), with a uniformly random
///                     policy's level on the validation starts
///   checkpoints/      one checkpoint per trial; --resume continues from them
///   intermediate/     with models_every: trial-01-episode-000250.h5 ..., each trial's model
///                     after every models_every episodes (TrialOptions::models_every)
/// Outputs are written atomically once every trial is complete. A run removes the temporary
/// files a killed run left in the folder (h5::remove_stale_temporaries).
/// Thread safety: one run at a time per folder.

#include <atomic>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "fsrl/run/curves.h"
#include "fsrl/run/trial.h"
#include "fsrl/run/trial_runner.h"

namespace fsrl::trainer {

/// The seed of the validation starts: apart from the trials' own (seed + index, derived) and from
/// the held-out evaluations the docs quote (evaluate --seed 7).
inline constexpr std::uint64_t kValidationSeed = 1'000'003;

/// Refuses to train into `out` if it holds a run's outputs (checkpoints, intermediate models,
/// trial-NN.h5, model.h5, curves.h5, curves.png), or with `overwrite` removes them; nothing
/// else in the folder is touched. @throws Error naming the folder and the ways on.
void refuse_or_clear_previous_run(const std::string& out, bool overwrite);

struct RunOptions {
  std::string scenario;
  std::string out;                 ///< output folder (created)
  int trials = 1;
  int jobs = 1;                    ///< threads
  std::uint64_t seed = 1;
  std::int64_t episodes = 0;       ///< 0: the scenario's
  std::string kernel;              ///< empty: the scenario's
  std::string label;               ///< for plots; default the scenario's name and kernel
  std::int64_t checkpoint_every = 100;
  std::int64_t models_every = 0;   ///< 0: no intermediate models
  /// A folder that holds a run (finished or interrupted) is refused unless `resume` (go on with
  /// it) or `overwrite` (remove its outputs and start over).
  bool resume = false;
  bool overwrite = false;
  const std::atomic<bool>* stop = nullptr;
  /// The sandbox limits of every trial (TrialOptions::limits); `stop` above takes precedence.
  SandboxLimits limits;
  /// Over every trial's scenario declarations (Scenario::load): `--set section.key=value`.
  std::vector<std::string> overrides;
  /// Greedy episodes per trial on validation starts (evaluate(), seed `validation_seed`) to pick
  /// model.h5 by; 0: pick by the training curves (best_trial).
  int validation_episodes = 0;
  std::uint64_t validation_seed = kValidationSeed;
  /// Episodes of a uniformly random policy on the validation starts whose means per column go
  /// into curves.h5 as the curves' random-policy level; 0: none.
  int random_policy_episodes = 100;
  /// Where the trials run; null: on `jobs` threads of this process. Validation and the random
  /// policy's level run on this process's threads either way.
  TrialRunner* runner = nullptr;
  /// Progress: (trial, episode, row) after every episode, from any thread of this process.
  std::function<void(int trial, std::int64_t episode, const std::vector<double>& row)> on_episode;
};

struct RunResult {
  bool complete = false;       ///< false: stopped, checkpoints written
  Curves curves;
  int best_trial = 0;
  /// With validation: per trial, the score it was picked by (the sum of the environment's score
  /// metrics, lowest best; or minus the return) and its mean headline metrics on the validation
  /// starts (curves.headline_metrics). Empty without validation.
  std::vector<double> validation_score;
  std::vector<std::vector<double>> validation_headline;
  std::vector<TrialResult> trials;
  double seconds = 0;
  int threads = 1;             ///< the trials ran on this many threads (over all processes)
};

/// @throws what run_trial throws (the first error of any trial, after the others stopped).
RunResult run_training(const RunOptions& options);

/// The index of the best trial: by the sum of the environment's score metrics over the last
/// tenth of the episodes (lowest wins), or by the return there (highest wins) if it names none.
int best_trial(const Curves& curves);

}  // namespace fsrl::trainer
