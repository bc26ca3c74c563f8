#pragma once
/// @file
/// Evaluating a model file the way a robot runs it: the runtime loads and validates it
/// (Policy::load, plugin from the plugin path) and decides greedily (fsrl::decide); the trainer
/// only supplies the world and the scenario's starts and features. Or a uniformly random policy
/// over the scenario's actions, as the baseline; or the environment's oracle, as the ceiling.
/// Thread safety: none needed; one call runs one evaluation.

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "fsrl/scenario/lua_sandbox.h"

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
  std::vector<std::string> overrides;  ///< over the scenario's declarations (Scenario::load)
  std::string svg;        ///< the kick only: draw the first episode with a touch (or, if none
                          ///< touches, the first) here; empty: no picture
  /// A gallery here (SVG): the first `gallery_episodes` episodes side by side at the same scale,
  /// then a map of where every episode started and how it went; empty: none. The same seed
  /// gives the same starts for every model. @throws Error if the environment cannot draw.
  std::string gallery;
  int gallery_episodes = 12;
  /// 3-D replays here (one self-contained HTML page, sim/replay.h): the first `html_episodes`
  /// episodes, selectable in the page; empty: none. @throws Error if the environment has none.
  std::string html;
  int html_episodes = 12;
  /// Trusted HTML around the page's viewer (train's report.html), else the viewer fills the page.
  std::string html_before, html_after;
  std::string html_title;  ///< the page's title; empty: who, the scenario and the seed
};

struct EvaluationResult {
  std::vector<std::string> metrics;   ///< return, decisions, then the environment's and the scenario's
  std::vector<std::string> headline_metrics;  ///< what tables show first (EpisodeMetrics)
  std::vector<double> mean, standard_error;
  std::vector<std::vector<double>> rows;  ///< per episode
  double decide_ns_median = 0;  ///< runtime decision latency (features + Q + argmax)
  double decide_ns_p99 = 0;
  std::int64_t decisions = 0;
  /// The mean of metric `name`. @throws Error if there is no such metric.
  double mean_of(const std::string& name) const;
};

/// How results are ranked, by the oracle's search over candidates and by train's validation
/// over trials: a higher value of the environment's success metric first (if it names one), then
/// a lower sum of its score metrics, or, if it names none, a higher return.
struct Rank {
  double success = 0;
  double score = 0;  ///< lower is better
};
/// The rank of a result whose metrics `value` gives by name.
Rank rank_of(const std::string& success_metric, const std::vector<std::string>& score_metrics,
             const std::function<double(const std::string&)>& value);
/// True if `a` ranks above `b` (equals do not).
bool outranks(const Rank& a, const Rank& b);

/// @throws Error (model, plugin), ScriptError (scenario).
EvaluationResult evaluate(const EvaluationOptions& options);

}  // namespace fsrl::trainer
