#include "fsrl/trainer/evaluate.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>

#include "fsrl/error.h"
#include "fsrl/policy.h"
#include "fsrl/trainer/choosers.h"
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
  } else {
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

  EvaluationResult r;
  r.metrics = {"return", "decisions"};
  for (const auto& m : env->metric_names()) r.metrics.push_back(m);
  std::vector<double> metrics(env->metric_names().size());
  // The picture: the first notable episode (the kick: with a touch), else the first.
  const bool want_picture = !o.svg.empty() && env->can_draw();
  std::string picture;
  bool drawn_notable = false;
  for (int ep = 0; ep < o.episodes; ++ep) {
    const bool draw = want_picture && !drawn_notable;
    env->set_recording(draw);
    const EpisodeResult e = run_episode(*scenario, *env, *chooser, start_rng, spec.state.size());
    if (draw) {
      drawn_notable = env->notable();
      if (ep == 0 || drawn_notable) {
        picture = env->picture((o.random_policy ? std::string("random policy") : o.model) +
                               ", episode " + std::to_string(ep + 1) +
                               (drawn_notable ? std::string(" (the first ") + env->notable_name() + ")" : ""));
      }
    }
    env->metrics(metrics);
    std::vector<double> row = {e.ret, static_cast<double>(e.decisions)};
    row.insert(row.end(), metrics.begin(), metrics.end());
    r.rows.push_back(row);
    r.decisions += e.decisions;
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
