#pragma once
// train's report.html: one self-contained page per run, beside curves.png: the trials' table
// (training's last tenth and validation), the learning curves (curves.png inlined), the picked
// model's first validation episodes as 3-D replays (sim/replay.h; where the environment has
// none, the page has no viewer), and the scenario: its file and the --set overrides.

#include <string>

#include "fsrl/run/training_run.h"

namespace fsrl::trainer::cli {

/// Writes `o.out`/report.html and returns its path. `curves_png`: the plot, or "" if none was
/// drawn. @throws Error if it cannot be written.
std::string write_report(const RunOptions& o, const RunResult& r, const std::string& curves_png, int replays = 4);

}  // namespace fsrl::trainer::cli
