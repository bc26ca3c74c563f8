#include "fsrl/trainer/evaluate.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>

#include "fsrl/error.h"
#include "fsrl/policy.h"
#include "fsrl/trainer/choosers.h"
#include "fsrl/trainer/environment.h"
#include "fsrl/trainer/episode.h"
#include "fsrl/trainer/rng.h"
#include "fsrl/trainer/scenario.h"

namespace fsrl::trainer {
namespace {

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  const auto k = static_cast<std::size_t>(q * static_cast<double>(v.size() - 1));
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
  return v[k];
}

// The commands' ranges (SI) from the scenario's action values, in the environment's order.
std::vector<CommandRange> command_ranges(const Environment& env, const ScenarioSpec& spec) {
  std::vector<CommandRange> ranges;
  for (const OutputSpec& out : env.outputs()) {
    const auto a = std::find_if(spec.actions.begin(), spec.actions.end(),
                                [&](const ActionDim& d) { return d.name == out.name; });
    if (a == spec.actions.end()) throw Error("the scenario sets no '" + out.name + "' command");
    const auto [lo, hi] = std::minmax_element(a->values.begin(), a->values.end());
    ranges.push_back({*lo * a->to_si, *hi * a->to_si});
  }
  return ranges;
}

// True if `row` is better than `than` for the oracle's search: success first, then the lower
// sum of the score metrics (or the higher return).
bool better(const Environment& env, const std::vector<std::string>& names,
            const std::vector<double>& row, const std::vector<double>& than) {
  auto at = [&](const std::string& name) {
    return static_cast<std::size_t>(std::find(names.begin(), names.end(), name) - names.begin());
  };
  const std::string success = env.success_metric();
  if (!success.empty() && row[at(success)] != than[at(success)]) return row[at(success)] > than[at(success)];
  const auto score = env.score_metrics();
  if (score.empty()) return row[0] > than[0];
  double a = 0, b = 0;
  for (const auto& m : score) a += row[at(m)], b += than[at(m)];
  return a < b;
}

}  // namespace

EvaluationResult evaluate(const EvaluationOptions& o) {
  auto scenario = Scenario::load(o.scenario, o.limits);
  auto env = make_environment(scenario->spec().environment, scenario->spec().decision_period);
  scenario->bind(*env);
  const ScenarioSpec& spec = scenario->spec();
  std::unique_ptr<Chooser> chooser;
  PolicyChooser* greedy = nullptr;
  Rng start_rng(derive_seed(o.seed, 100)), action_rng(derive_seed(o.seed, 101));
  if (o.random_policy) {
    chooser = std::make_unique<RandomChooser>(spec.actions, action_rng);
  } else if (!o.oracle) {
    auto policy = Policy::load(o.model);
    const auto& dims = policy->model().state;
    bool same = dims.size() == spec.state.size();
    for (std::size_t i = 0; same && i < dims.size(); ++i) same = dims[i].name == spec.state[i].name;
    if (!same) {
      auto names = [](const std::vector<StateDim>& d) {
        std::string s;
        for (const auto& x : d) s += (s.empty() ? "" : ", ") + x.name;
        return s;
      };
      throw Error(o.model + ": its state (" + names(dims) + ") is not the scenario's (" +
                  names(spec.state) + ")");
    }
    auto p = std::make_unique<PolicyChooser>(std::move(policy), *env);
    greedy = p.get();
    chooser = std::move(p);
  }
  const std::vector<CommandRange> ranges = o.oracle ? command_ranges(*env, spec) : std::vector<CommandRange>{};
  if (o.oracle && !env->oracle(0, ranges)) {
    throw Error("the environment '" + spec.environment + "' has no oracle");
  }
  const std::string who = o.random_policy ? std::string("random policy") : o.oracle ? std::string("oracle") : o.model;

  EvaluationResult r;
  r.metrics = {"return", "decisions"};
  for (const auto& m : env->metric_names()) r.metrics.push_back(m);
  std::vector<double> metrics(env->metric_names().size());
  // The picture: the first notable episode (the kick: with a touch), else the first.
  const bool want_picture = !o.svg.empty() && env->can_draw();
  std::string picture;
  bool drawn_notable = false;
  // One episode from `rng` with `c`: its row (return, decisions, metrics).
  auto run = [&](Chooser& c, Rng& rng) {
    const EpisodeResult e = run_episode(*scenario, *env, c, rng, spec.state.size());
    env->metrics(metrics);
    std::vector<double> row = {e.ret, static_cast<double>(e.decisions)};
    row.insert(row.end(), metrics.begin(), metrics.end());
    r.decisions += e.decisions;
    return row;
  };
  for (int ep = 0; ep < o.episodes; ++ep) {
    const bool draw = want_picture && !drawn_notable;
    std::vector<double> row;
    if (o.oracle) {
      // Every candidate from the same start; the best one's row, and its picture.
      const Rng start = start_rng;
      int best = -1;
      env->set_recording(false);
      for (int i = 0;; ++i) {
        const auto candidate = env->oracle(i, ranges);
        if (!candidate) break;
        Rng rng = start;
        std::vector<double> candidate_row = run(*candidate, rng);
        start_rng = rng;
        if (best < 0 || better(*env, r.metrics, candidate_row, row)) {
          best = i;
          row = std::move(candidate_row);
        }
      }
      if (draw) {
        env->set_recording(true);
        Rng rng = start;
        run(*env->oracle(best, ranges), rng);
      }
    } else {
      env->set_recording(draw);
      row = run(*chooser, start_rng);
    }
    if (draw) {
      drawn_notable = env->notable();
      if (ep == 0 || drawn_notable) {
        picture = env->picture(who + ", episode " + std::to_string(ep + 1) +
                               (drawn_notable ? std::string(" (the first ") + env->notable_name() + ")" : ""));
      }
    }
    r.rows.push_back(row);
  }
  const std::size_t n = r.rows.size();
  for (std::size_t c = 0; c < r.metrics.size(); ++c) {
    double sum = 0, sq = 0;
    for (const auto& row : r.rows) sum += row[c];
    const double mean = sum / static_cast<double>(n);
    for (const auto& row : r.rows) sq += (row[c] - mean) * (row[c] - mean);
    r.mean.push_back(mean);
    r.standard_error.push_back(n > 1 ? std::sqrt(sq / static_cast<double>(n - 1) / static_cast<double>(n)) : 0);
  }
  if (greedy) {
    r.decide_ns_median = percentile(greedy->latencies_ns(), 0.5);
    r.decide_ns_p99 = percentile(greedy->latencies_ns(), 0.99);
  }
  if (want_picture) {
    std::ofstream out(o.svg);
    out << picture;
    if (!out) throw Error(o.svg + ": cannot write the picture");
  }
  return r;
}

}  // namespace fsrl::trainer
