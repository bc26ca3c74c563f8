#pragma once
// Where the trainer finds its shipped files, and the plots it draws with them.

#include <string>
#include <utility>
#include <vector>

namespace fsrl::trainer::cli {

/// The scenario folder: FSRL_SCRIPTS if set, the installed share/fsrl/scenarios beside the
/// program, or the source tree's scripts/ (a build tree: edits need no rebuild).
std::string scenarios_dir();

/// A scenario as the command line names it: a file that exists, else a bare name (no '/') of
/// one in scenarios_dir(), with or without ".lua" (`fsrl-train train inwalk_kick_sharp`).
/// Returns the path, or an empty string if there is neither.
std::string find_scenario(const std::string& given);

/// Runs the plotting script `name` (trainer/NAME, or the installed share/fsrl/NAME) with
/// `args` under Debian's python3. Prints why and returns false if it cannot.
bool run_plot_script(const std::string& name, const std::vector<std::string>& args);

/// Draws mean and standard error over trials of each (label, curves.h5) into `png` with
/// trainer/plot_curves.py (matplotlib). Prints why and returns false if it cannot.
bool plot_curves(const std::vector<std::pair<std::string, std::string>>& runs,
                 const std::string& png, const std::string& title);

}  // namespace fsrl::trainer::cli
