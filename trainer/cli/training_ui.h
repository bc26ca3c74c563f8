#pragma once
// What the train and experiment commands share: Ctrl-C handling, a run with progress bars,
// the summary table of a finished run.

#include <atomic>
#include <string>
#include <vector>

#include "fsrl/run/training_run.h"

namespace fsrl::trainer::cli {

inline constexpr int kExitInterrupted = 130;

/// The command line's answer to a script stuck in C (SandboxLimits::on_stuck): print the
/// message, end the process with `exit_code` (3, or 130 after a stop request).
[[noreturn]] void exit_stuck(int exit_code, const char* message);
/// Default sandbox limits with exit_stuck as the handler.
SandboxLimits cli_limits();
/// SIGINT and SIGTERM ask running trials to checkpoint and stop; `say_at_stop`, if not empty,
/// is written to stderr at the first of them, from the handler (under mpirun, where a lost rank
/// makes mpirun end the others with SIGTERM, then SIGKILL, before they could say anything later).
void install_stop_handlers(const std::string& say_at_stop = {});
/// The command line `argv` as a shell reads it back, with --resume (and without --overwrite).
std::string resume_command(int argc, char** argv);
/// The flag those signals set.
const std::atomic<bool>& stop_requested();
/// The curve columns of a scenario's runs, and the environment's headline metrics.
struct ScenarioColumns {
  std::vector<std::string> columns, headline_metrics;
};
ScenarioColumns columns_of(const std::string& scenario, const std::vector<std::string>& overrides = {});
/// What progress and summaries show: the headline metrics, else the return and the decisions.
std::vector<std::string> headline(const std::vector<std::string>& headline_metrics);
/// Runs `options` with progress bars; false if interrupted (checkpoints written).
bool train_with_progress(const RunOptions& options, bool quiet, RunResult& result);
/// Per-trial table of the last tenth's headline metrics, and where the time went.
void print_run_summary(const RunResult& result, const std::string& out);

}  // namespace fsrl::trainer::cli
