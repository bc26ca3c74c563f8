#include "fsrl/run/trial.h"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "fsrl/error.h"
#include "fsrl/model_file.h"
#include "fsrl/run/checkpoint.h"
#include "fsrl/learning/choosers.h"
#include "fsrl/learning/environment.h"
#include "fsrl/learning/episode.h"
#include "fsrl/learning/rng.h"
#include "fsrl/learning/sarsa.h"
#include "fsrl/scenario/scenario.h"

#ifndef FSRL_VERSION
#define FSRL_VERSION "unknown"
#endif

namespace fsrl::trainer {
namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

std::string file_hash(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return fnv1a_hex(s.str());
}

// The reproducible-builds convention: SOURCE_DATE_EPOCH, if set, is the date a file records.
std::string creation_date() {
  std::time_t t = std::time(nullptr);
  if (const char* epoch = std::getenv("SOURCE_DATE_EPOCH")) t = std::strtoll(epoch, nullptr, 10);
  char buf[32];
  std::tm tm{};
  gmtime_r(&t, &tm);
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

constexpr std::size_t kGolden = 32;

// "<prefix>-episode-000750.h5"
std::string intermediate_model_path(const std::string& prefix, std::int64_t episodes) {
  char suffix[40];
  std::snprintf(suffix, sizeof suffix, "-episode-%06lld.h5", static_cast<long long>(episodes));
  return prefix + suffix;
}

}  // namespace

std::vector<std::string> curve_columns(const Environment& env) {
  std::vector<std::string> columns = {"return", "decisions", "epsilon"};
  for (const auto& m : env.metric_names()) columns.push_back(m);
  return columns;
}

namespace {

TrialResult run_trial_uninterrupted(const TrialOptions& o) {
  const auto t_start = Clock::now();
  if (o.models_every > 0 && o.models_prefix.empty()) {
    throw Error("trial: models_every = " + std::to_string(o.models_every) +
                " needs models_prefix, where the intermediate models go");
  }
  SandboxLimits limits = o.limits;
  if (!limits.stop) limits.stop = o.stop;
  auto scenario = Scenario::load(o.scenario, limits);
  auto env = make_environment(scenario->spec().environment, scenario->spec().decision_period);
  scenario->bind(*env);
  ScenarioSpec spec = scenario->spec();
  if (!o.kernel.empty()) spec.basis.kernel = o.kernel;
  const std::int64_t episodes = o.episodes > 0 ? o.episodes : spec.learning.episodes;
  auto plugin = BasisPlugin::find(spec.basis.kernel);
  const std::string plugin_hash = file_hash(plugin->path());
  Learner learner(spec, plugin);

  TrialResult result;
  result.episodes = episodes;
  result.columns = curve_columns(*env);
  result.score_metrics = env->score_metrics();
  result.headline_metrics = env->headline_metrics();
  result.success_metric = env->success_metric();
  result.summary = spec.summary;
  Rng start_rng(derive_seed(o.seed, 0)), explore_rng(derive_seed(o.seed, 1));
  std::int64_t first = 0;
  std::vector<std::vector<double>> recent;  // last distinct states, for the golden examples

  if (o.resume && !o.checkpoint.empty() && std::filesystem::exists(o.checkpoint)) {
    const Checkpoint c = read_checkpoint(o.checkpoint);
    auto refuse = [&](const std::string& what) {
      throw Error(o.checkpoint + ": cannot resume: " + what +
                  " (use another output folder, or train without --resume to start over)");
    };
    if (c.scenario_hash != spec.hash) {
      refuse("the scenario changed (hash " + c.scenario_hash + ", now " + spec.hash + ")");
    }
    if (c.plugin_hash != plugin_hash) refuse("the basis plugin '" + plugin->path() + "' changed");
    if (c.kernel != spec.basis.kernel) refuse("it was trained with kernel " + c.kernel);
    if (c.seed != o.seed) refuse("it was trained with seed " + std::to_string(c.seed));
    if (c.episodes != episodes) refuse("it plans " + std::to_string(c.episodes) + " episodes");
    if (c.columns != result.columns || c.weights.size() != learner.weights().size()) {
      refuse("its layout does not fit");
    }
    learner.weights() = c.weights;
    start_rng.restore(c.rng_start);
    explore_rng.restore(c.rng_explore);
    first = c.next_episode;
    if (c.recent.size() % spec.state.size() != 0) refuse("its recent states do not fit");
    for (std::size_t i = 0; i < c.recent.size(); i += spec.state.size()) {
      recent.emplace_back(c.recent.begin() + static_cast<std::ptrdiff_t>(i),
                          c.recent.begin() + static_cast<std::ptrdiff_t>(i + spec.state.size()));
    }
    for (std::int64_t e = 0; e < first; ++e) {
      result.curve.emplace_back(c.curve.begin() + e * static_cast<std::ptrdiff_t>(c.columns.size()),
                                c.curve.begin() + (e + 1) * static_cast<std::ptrdiff_t>(c.columns.size()));
    }
  }

  auto save = [&](std::int64_t next) {
    if (o.checkpoint.empty()) return;
    Checkpoint c;
    c.scenario_hash = spec.hash;
    c.plugin_hash = plugin_hash;
    c.kernel = spec.basis.kernel;
    c.seed = o.seed;
    c.episodes = episodes;
    c.next_episode = next;
    c.rng_start = start_rng.save();
    c.rng_explore = explore_rng.save();
    c.weights = learner.weights();
    c.columns = result.columns;
    for (const auto& row : result.curve) c.curve.insert(c.curve.end(), row.begin(), row.end());
    for (const auto& s : recent) c.recent.insert(c.recent.end(), s.begin(), s.end());
    write_checkpoint(o.checkpoint, c);
  };

  // The model: the learner's weights, its own Q-values for the last states it decided on.
  auto current_model = [&] {
    Model model = learner.model();
    Learner::Step probe = learner.make_step();
    for (const auto& s : recent) {
      learner.evaluate(s, probe);
      learner.greedy(probe);  // the runtime's rule, what the model decides
      model.golden.states.insert(model.golden.states.end(), s.begin(), s.end());
      for (std::size_t k = 0; k < learner.num_agents(); ++k) {
        const std::span<const float> q = learner.q_values(probe, k);
        model.golden.q_values.insert(model.golden.q_values.end(), q.begin(), q.end());
      }
      model.golden.actions.insert(model.golden.actions.end(), probe.actions.begin(), probe.actions.end());
    }
    model.provenance = {
        {"scenario", std::filesystem::path(o.scenario).filename().string()},
        {"scenario_name", spec.name},
        {"scenario_hash", spec.hash},
        {"kernel", spec.basis.kernel},
        {"plugin_hash", plugin_hash},
        {"seed", static_cast<std::int64_t>(o.seed)},
        {"episodes", episodes},
        {"decomposition", std::string(spec.centralized ? "centralized" : "decentralized")},
        {"decision", spec.decision_period > 0 ? std::to_string(spec.decision_period) + " s"
                                              : std::string("half_step")},
        {"trainer", std::string("fsrl ") + FSRL_VERSION},
        {"date", creation_date()},
    };
    model.validate();
    return model;
  };

  std::vector<double> metrics(env->metric_names().size());
  SarsaChooser chooser(learner, explore_rng);
  EpisodeTimes times;
  EpisodeHooks hooks;
  hooks.times = &times;
  hooks.on_state = [&](std::span<const double> s) {  // the last distinct states
    if (!recent.empty() && std::equal(s.begin(), s.end(), recent.back().begin(), recent.back().end())) return;
    recent.emplace_back(s.begin(), s.end());
    if (recent.size() > kGolden) recent.erase(recent.begin());
  };

  for (std::int64_t ep = first; ep < episodes; ++ep) {
    if (o.stop && o.stop->load()) {
      save(ep);
      result.seconds_total = seconds_since(t_start);
      return result;
    }
    const double epsilon = exploration_rate(spec.learning, ep, episodes);
    chooser.set_epsilon(epsilon);
    const EpisodeResult episode = run_episode(*scenario, *env, chooser, start_rng, spec.state.size(), hooks);
    env->metrics(metrics);
    std::vector<double> row = {episode.ret, static_cast<double>(episode.decisions), epsilon};
    row.insert(row.end(), metrics.begin(), metrics.end());
    result.curve.push_back(row);
    result.decisions += episode.decisions;
    if (o.on_episode) o.on_episode(ep, row);
    // The intermediate model before the checkpoint: a trial killed between the two writes
    // resumes from the checkpoint before and writes the same model again.
    if (o.models_every > 0 && (ep + 1) % o.models_every == 0 && ep + 1 < episodes) {
      Model model = current_model();
      model.provenance["trained_episodes"] = ep + 1;
      write_model_file(intermediate_model_path(o.models_prefix, ep + 1), model);
    }
    if (o.checkpoint_every > 0 && (ep + 1) % o.checkpoint_every == 0 && ep + 1 < episodes) {
      save(ep + 1);
    }
  }

  save(episodes);  // resuming a finished trial rebuilds its outputs without training again
  result.model = current_model();
  result.complete = true;
  result.seconds_sim = times.environment;
  result.seconds_lua = times.task;
  result.seconds_learning = times.chooser;
  result.seconds_total = seconds_since(t_start);
  return result;
}

}  // namespace

TrialResult run_trial(const TrialOptions& o) {
  try {
    return run_trial_uninterrupted(o);
  } catch (const Interrupted&) {
    return TrialResult{};  // stopped inside a script call: the last checkpoint stands
  }
}

}  // namespace fsrl::trainer
