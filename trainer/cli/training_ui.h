#pragma once
// What the train and experiment commands share: Ctrl-C handling, a run with progress bars,
// the summary table of a finished run.

#include <string>
#include <vector>

#include "fsrl/trainer/training_run.h"

namespace fsrl::trainer::cli {

inline constexpr int kExitInterrupted = 130;

/// SIGINT and SIGTERM ask running trials to checkpoint and stop.
void install_stop_handlers();
/// The curve columns of a scenario's runs, and the ones progress and summaries show.
std::vector<std::string> columns_of(const std::string& scenario);
std::vector<std::string> headline(const std::vector<std::string>& columns);
/// Runs `options` with progress bars; false if interrupted (checkpoints written).
bool train_with_progress(const RunOptions& options, bool quiet, RunResult& result);
/// Per-trial table of the last tenth's headline metrics, and where the time went.
void print_run_summary(const RunResult& result, const std::string& out);

}  // namespace fsrl::trainer::cli
