#pragma once
/// @file
/// Where a training run's trials run. Without a runner (RunOptions::runner null) they run on
/// this process's threads (run_trials_here); fsrl-train under mpirun passes a runner that
/// spreads them over the MPI ranks (trainer/mpi/mpi_cluster.h). Either way every trial is
/// run_trial() with its own options, so the results do not depend on where it ran.
/// Not real-time.

#include <vector>

#include "fsrl/run/trial.h"

namespace fsrl::trainer {

class TrialRunner {
 public:
  virtual ~TrialRunner() = default;
  /// Runs every trial of `trials` (each to completion, or until its stop flag says stop) on
  /// `jobs` threads per process and puts its result at the same index of `results` (resized).
  /// Every trial's on_episode is called on this process, from any of its threads. Returns the
  /// number of threads the trials ran on, over all processes.
  /// @throws the first error of any trial (ScriptError, Error), once the others have stopped.
  virtual int run(const std::vector<TrialOptions>& trials, int jobs, std::vector<TrialResult>& results) = 0;
};

/// The default: the trials on up to `jobs` threads of this process (parallel_for).
int run_trials_here(const std::vector<TrialOptions>& trials, int jobs, std::vector<TrialResult>& results);

}  // namespace fsrl::trainer
