#include "fsrl/trainer/evaluate.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>

#include "fsrl/error.h"
#include "fsrl/policy.h"
#include "fsrl/sim/top_down_svg.h"
#include "fsrl/trainer/kick_environment.h"
#include "fsrl/trainer/rng.h"
#include "fsrl/trainer/scenario.h"

namespace fsrl::trainer {
namespace {

// How each agent output of the model reaches the environment's command vector.
struct OutputMap {
  std::size_t agent, output, command;
  double to_si;
};

std::vector<OutputMap> map_outputs(const Policy& policy, const Environment& env) {
  std::vector<OutputMap> out;
  const auto& outputs = env.outputs();
  std::vector<bool> set(outputs.size(), false);
  for (std::size_t k = 0; k < policy.num_agents(); ++k) {
    const Agent& a = policy.model().agents[k];
    for (std::size_t p = 0; p < a.num_outputs(); ++p) {
      std::size_t c = outputs.size();
      for (std::size_t i = 0; i < outputs.size(); ++i) c = outputs[i].name == a.outputs[p] ? i : c;
      if (c == outputs.size()) throw Error("model output '" + a.outputs[p] + "' is not a command of the environment");
      double factor = NAN;
      for (const auto& [unit, f] : outputs[c].units) factor = unit == a.output_units[p] ? f : factor;
      if (std::isnan(factor)) throw Error("model output '" + a.outputs[p] + "': unit '" + a.output_units[p] + "' unknown to the environment");
      out.push_back({k, p, c, factor});
      set[c] = true;
    }
  }
  for (std::size_t i = 0; i < outputs.size(); ++i) {
    if (!set[i]) throw Error("the model sets no '" + outputs[i].name + "' command");
  }
  return out;
}

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  const auto k = static_cast<std::size_t>(q * static_cast<double>(v.size() - 1));
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
  return v[k];
}

}  // namespace

EvaluationResult evaluate(const EvaluationOptions& o) {
  auto scenario = Scenario::load(o.scenario);
  auto env = make_environment(scenario->spec().environment, scenario->spec().decision_period);
  scenario->bind(*env);
  const ScenarioSpec& spec = scenario->spec();
  std::shared_ptr<const Policy> policy;
  std::vector<OutputMap> outputs;
  if (!o.random_policy) {
    policy = Policy::load(o.model);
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
    outputs = map_outputs(*policy, *env);
  }
  std::unique_ptr<Workspace> ws = policy ? std::make_unique<Workspace>(*policy) : nullptr;

  EvaluationResult r;
  r.metrics = {"return", "decisions"};
  for (const auto& m : env->metric_names()) r.metrics.push_back(m);
  Rng start_rng(derive_seed(o.seed, 100)), action_rng(derive_seed(o.seed, 101));
  std::vector<double> state(spec.state.size()), command(env->outputs().size());
  std::vector<double> metrics(env->metric_names().size()), latency;
  // The picture: the first episode with a touch (the first episode if none touches).
  sim::EpisodeTrace trace, drawn;
  bool drawn_touch = false;
  auto* kick = dynamic_cast<KickEnvironment*>(env.get());
  for (int ep = 0; ep < o.episodes; ++ep) {
    const bool draw = !drawn_touch && !o.svg.empty() && kick;
    if (draw) {
      trace.samples.clear();
      trace.field = kick->world().params().field;
      kick->set_trace([&](const sim::Observation& ob) { trace.samples.push_back(ob); });
    }
    scenario->reset(start_rng, *env);
    scenario->observe(*env);
    if (draw) trace.samples.push_back(kick->observation());
    double ret = 0;
    std::int64_t decisions = 0;
    for (;;) {
      scenario->features(state);
      if (policy) {
        const auto t0 = std::chrono::steady_clock::now();
        const DecideStatus status = decide(*policy, state, *ws);
        latency.push_back(std::chrono::duration<double, std::nano>(std::chrono::steady_clock::now() - t0).count());
        if (status != DecideStatus::kOk) throw Error(std::string("decide refused the state: ") + to_string(status));
        for (const auto& m : outputs) {
          command[m.command] = policy->action_value(m.agent, static_cast<std::size_t>(ws->actions()[m.agent]), m.output) * m.to_si;
        }
      } else {
        for (std::size_t i = 0; i < spec.actions.size(); ++i) {
          const auto& a = spec.actions[i];
          command[i] = a.values[action_rng.below(a.values.size())] * a.to_si;
        }
      }
      ++decisions;
      env->step(command);
      scenario->observe(*env);
      ret += scenario->reward();
      if (scenario->terminal() || env->ended()) break;
    }
    if (draw) {
      kick->set_trace({});
      drawn_touch = kick->kick().touched;
      if (ep == 0 || drawn_touch) {
        drawn = trace;
        drawn.title = (o.random_policy ? std::string("random policy") : o.model) + ", episode " +
                      std::to_string(ep + 1) + (drawn_touch ? " (the first with a touch)" : "");
      }
    }
    env->metrics(metrics);
    std::vector<double> row = {ret, static_cast<double>(decisions)};
    row.insert(row.end(), metrics.begin(), metrics.end());
    r.rows.push_back(row);
    r.decisions += decisions;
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
  r.decide_ns_median = percentile(latency, 0.5);
  r.decide_ns_p99 = percentile(latency, 0.99);
  if (!o.svg.empty() && kick) {
    std::ofstream out(o.svg);
    out << sim::top_down_svg(drawn);
    if (!out) throw Error(o.svg + ": cannot write the picture");
  }
  return r;
}

}  // namespace fsrl::trainer
