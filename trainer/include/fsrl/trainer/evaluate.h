#pragma once
/// @file
/// Evaluating a model file the way a robot runs it: the runtime loads and validates it
/// (Policy::load, plugin from the plugin path) and decides greedily (fsrl::decide); the trainer
/// only supplies the world and the scenario's starts and features. Or a uniformly random policy
/// over the scenario's actions, as the baseline; or the environment's oracle, as the ceiling.
/// Thread safety: none needed; one call runs one evaluation.

#include <cstdint>
#include <string>
#include <vector>

#include "fsrl/trainer/lua_sandbox.h"

namespace fsrl::trainer {

struct EvaluationOptions {
  std::string model;      ///< model file; ignored with random_policy
  std::string scenario;   ///< starts, features and termination
  int episodes = 100;
  std::uint64_t seed = 1;
  bool random_policy = false;
  /// The environment's oracle instead of a model (Environment::oracle): from every start each
  /// candidate runs, and the best counts (success first, then the lowest score metrics), within
  /// the scenario's command ranges. @throws Error if the environment has none.
  bool oracle = false;
  SandboxLimits limits;   ///< of the scenario's sandbox
  std::string svg;        ///< the kick only: draw the first episode with a touch (or, if none
                          ///< touches, the first) here; empty: no picture
  /// A gallery here (SVG): the first `gallery_episodes` episodes side by side at the same scale,
  /// then a map of where every episode started and how it went; empty: none. The same seed
  /// gives the same starts for every model. @throws Error if the environment cannot draw.
  std::string gallery;
  int gallery_episodes = 12;
};

struct EvaluationResult {
  std::vector<std::string> metrics;   ///< return, decisions, then the environment's
  std::vector<double> mean, standard_error;
  std::vector<std::vector<double>> rows;  ///< per episode
  double decide_ns_median = 0;  ///< runtime decision latency (features + Q + argmax)
  double decide_ns_p99 = 0;
  std::int64_t decisions = 0;
};

/// @throws Error (model, plugin), ScriptError (scenario).
EvaluationResult evaluate(const EvaluationOptions& options);

}  // namespace fsrl::trainer
