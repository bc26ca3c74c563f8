#pragma once
// The paper's experiments, one command each: Figure 4 (proposed vs base state model, Gaussian
// RBF), Figure 5 (the five kernels, proposed model, K = 50), and the 3-D Mountain Car check
// (D-RL vs C-RL with 5 and 9 joint actions, the authors' settings); figure5-default (Figure 5's
// kernels on the default scenario, inwalk_kick_sharp.lua); and kick-reliability (the previous
// default scenario, K = 500, against the default). Each condition is a resumable training run
// in its own folder; the results folder gets table.md, table.csv and figure.png, and for
// kick-reliability and figure5-default also every trial's model evaluated on held-out starts,
// with the oracle's ceiling on the same starts: reliability.md, reliability.csv and
// reliability.png. figure5-factorial (the paper's scenario) and figure5-factorial-default: the
// kernels crossed with support radius, normalisation and optionally step sizes (factorial.h),
// every trial evaluated on held-out starts; factorial.md, factorial.csv and factorial.png.

#include <cstdint>
#include <string>
#include <vector>

#include "fsrl/run/trial_runner.h"
#include "paths.h"

namespace fsrl::trainer::cli {

struct ExperimentOptions {
  std::string name;  ///< figure4, figure5, figure5-default, figure5-factorial(-default), mountain-car, kick-reliability
  std::string out;
  std::string scripts = scenarios_dir();
  int trials = 15;
  std::int64_t episodes = 0;  ///< 0: the scenarios'
  int jobs = 0;  ///< threads for trials and evaluations (the command line: the cores)
  std::uint64_t seed = 1;
  /// --set SECTION.KEY=VALUE over every condition's scenario (Scenario::load), its training and
  /// its held-out evaluations; recorded in the models' provenance and in table.md.
  std::vector<std::string> overrides;
  bool resume = false, overwrite = false, quiet = false;
  /// figure5-factorial: step sizes tried in every cell besides the scenario's.
  std::vector<double> alphas;
  /// kick-reliability, figure5-default, figure5-factorial: the held-out starts every trial's
  /// model is evaluated on.
  int held_out_episodes = 300;
  std::uint64_t held_out_seed = 7;
  /// Where the trials run (RunOptions::runner); null: this process's threads.
  TrialRunner* runner = nullptr;
};

/// False if interrupted. @throws on errors.
bool run_experiment(const ExperimentOptions& options);

}  // namespace fsrl::trainer::cli
