#include "fsrl/run/training_run.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "fsrl/error.h"
#include "fsrl/model_file.h"
#include "fsrl/run/evaluate.h"
#include "fsrl/scenario/scenario.h"
#include "fsrl/learning/parallel.h"
#include "fsrl/h5/h5.h"

namespace fsrl::trainer {

namespace {

// "trial-01" + suffix for trial index 0.
std::string trial_name(int t, const char* suffix) {
  char name[32];
  std::snprintf(name, sizeof name, "trial-%02d%s", t + 1, suffix);
  return name;
}

// Evaluates every trial's model greedily on the validation starts and picks the best.
void validate(const RunOptions& o, RunResult& result) {
  namespace fs = std::filesystem;
  const Curves& c = result.curves;
  const std::size_t trials = result.trials.size();
  result.validation_score.assign(trials, 0);
  result.validation_headline.assign(trials, {});
  std::vector<Rank> ranks(trials);
  parallel_for(static_cast<int>(trials), o.jobs, [&](int t) {
    EvaluationOptions e;
    e.model = (fs::path(o.out) / trial_name(t, ".h5")).string();
    e.scenario = o.scenario;
    e.episodes = o.validation_episodes;
    e.seed = o.validation_seed;
    e.limits = o.limits;
    e.overrides = o.overrides;
    const EvaluationResult r = evaluate(e);
    const auto i = static_cast<std::size_t>(t);
    ranks[i] = rank_of(c.success_metric, c.score_metrics, [&](const std::string& m) { return r.mean_of(m); });
    result.validation_score[i] = ranks[i].score;
    for (const auto& m : c.headline_metrics) result.validation_headline[i].push_back(r.mean_of(m));
  });
  int best = 0;  // the first of equals
  for (std::size_t t = 1; t < trials; ++t) {
    if (outranks(ranks[t], ranks[static_cast<std::size_t>(best)])) best = static_cast<int>(t);
  }
  result.best_trial = best;
}

// The means of a uniformly random policy per curve column (NaN for a column it has none of).
void random_policy_level(const RunOptions& o, Curves& c) {
  EvaluationOptions e;
  e.scenario = o.scenario;
  e.random_policy = true;
  e.episodes = o.random_policy_episodes;
  e.seed = o.validation_seed;
  e.limits = o.limits;
  e.overrides = o.overrides;
  const EvaluationResult r = evaluate(e);
  c.random_policy.assign(c.columns.size(), NAN);
  for (std::size_t k = 0; k < c.columns.size(); ++k) {
    for (std::size_t m = 0; m < r.metrics.size(); ++m) {
      if (r.metrics[m] == c.columns[k]) c.random_policy[k] = r.mean[m];
    }
  }
  c.random_policy_episodes = o.random_policy_episodes;
}

}  // namespace

int run_trials_here(const std::vector<TrialOptions>& trials, int jobs, std::vector<TrialResult>& results) {
  results.assign(trials.size(), TrialResult{});
  return parallel_for(static_cast<int>(trials.size()), jobs,
                      [&](int t) { results[static_cast<std::size_t>(t)] = run_trial(trials[static_cast<std::size_t>(t)]); });
}

int best_trial(const Curves& c) {
  const std::size_t n = c.episodes();
  const std::size_t first = n - std::max<std::size_t>(1, n / 10);
  std::vector<int> ranked;
  for (const auto& name : c.score_metrics) ranked.push_back(c.column(name));
  const bool by_metrics = !ranked.empty() && std::find(ranked.begin(), ranked.end(), -1) == ranked.end();
  const int r = c.column("return");
  int best = 0;
  double best_score = 0;
  for (std::size_t t = 0; t < c.trials.size(); ++t) {
    double score = 0;
    if (by_metrics) {
      for (const int column : ranked) score += c.trial_mean(t, column, first, n);
    } else {
      score = -c.trial_mean(t, r, first, n);
    }
    if (t == 0 || score < best_score) {
      best = static_cast<int>(t);
      best_score = score;
    }
  }
  return best;
}

namespace {

// A run's outputs in `out`: its checkpoints and intermediate models, the trials' models, the
// picked model, the curves and their picture (not the temporaries of a killed write).
std::vector<std::filesystem::path> run_outputs(const std::filesystem::path& out) {
  namespace fs = std::filesystem;
  std::vector<fs::path> found;
  std::error_code ec;
  if (!fs::is_directory(out, ec)) return found;
  auto ends = [](const std::string& name, const std::string& suffix) {
    return name.size() >= suffix.size() && name.compare(name.size() - suffix.size(), suffix.size(), suffix) == 0;
  };
  // trial-01.h5, trial-01.ckpt.h5, trial-01-episode-...h5, trial-01.progress.csv
  auto is_trial_file = [&](const std::string& name) {
    return name.rfind("trial-", 0) == 0 && (ends(name, ".h5") || ends(name, ".progress.csv"));
  };
  for (const char* folder : {"checkpoints", "intermediate"}) {
    if (!fs::is_directory(out / folder, ec)) continue;
    for (const auto& entry : fs::directory_iterator(out / folder, ec)) {
      if (is_trial_file(entry.path().filename().string())) found.push_back(entry.path());
    }
  }
  for (const auto& entry : fs::directory_iterator(out, ec)) {
    const std::string name = entry.path().filename().string();
    if (is_trial_file(name) || name == "model.h5" || name == "curves.h5" || name == "curves.png") {
      found.push_back(entry.path());
    }
  }
  std::sort(found.begin(), found.end());
  return found;
}

}  // namespace

void refuse_or_clear_previous_run(const std::string& out, bool overwrite) {
  namespace fs = std::filesystem;
  const auto outputs = run_outputs(out);
  if (outputs.empty()) return;
  if (!overwrite) {
    throw Error("train: " + out + " holds a run (" + outputs.front().lexically_relative(out).string() +
                (outputs.size() > 1 ? " and " + std::to_string(outputs.size() - 1) + " more" : std::string()) +
                "): continue it with --resume, or train into a new folder, or start over with --overwrite");
  }
  for (const auto& p : outputs) fs::remove_all(p);
}

RunResult run_training(const RunOptions& o) {
  namespace fs = std::filesystem;
  const auto t0 = std::chrono::steady_clock::now();
  if (o.out.find('\0') != std::string::npos) throw Error("train: the output folder's name holds a NUL byte");
  if (o.resume && o.overwrite) throw UsageError("train: resume and overwrite exclude each other");
  if (!o.resume) refuse_or_clear_previous_run(o.out, o.overwrite);
  fs::create_directories(fs::path(o.out) / "checkpoints");
  if (o.models_every > 0) fs::create_directories(fs::path(o.out) / "intermediate");
  // A process killed while writing a checkpoint or an output leaves its temporary file.
  for (const auto& folder : {fs::path(o.out), fs::path(o.out) / "checkpoints", fs::path(o.out) / "intermediate"}) {
    h5::remove_stale_temporaries(folder.string());  // a folder that is not there has none
  }
  RunResult result;
  // The sources as they are now: every trial must read the same (an edit during the run is refused).
  const std::string scenario_hash = Scenario::load(o.scenario, o.limits, o.overrides)->spec().hash;
  std::vector<TrialOptions> trials(static_cast<std::size_t>(o.trials));
  for (int t = 0; t < o.trials; ++t) {
    TrialOptions& to = trials[static_cast<std::size_t>(t)];
    to.scenario = o.scenario;
    to.seed = o.seed + static_cast<std::uint64_t>(t);
    to.episodes = o.episodes;
    to.kernel = o.kernel;
    to.checkpoint = (fs::path(o.out) / "checkpoints" / trial_name(t, ".ckpt.h5")).string();
    to.checkpoint_every = o.checkpoint_every;
    to.models_every = o.models_every;
    to.models_prefix = (fs::path(o.out) / "intermediate" / trial_name(t, "")).string();
    to.progress_csv = (fs::path(o.out) / trial_name(t, ".progress.csv")).string();
    to.resume = o.resume;
    to.stop = o.stop;
    to.limits = o.limits;
    to.overrides = o.overrides;
    to.scenario_hash = scenario_hash;
    if (o.on_episode) {
      to.on_episode = [&, t](std::int64_t ep, const std::vector<double>& row) { o.on_episode(t, ep, row); };
    }
  }
  result.threads = o.runner ? o.runner->run(trials, o.jobs, result.trials)
                            : run_trials_here(trials, o.jobs, result.trials);
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  for (const auto& t : result.trials) {
    if (!t.complete) return result;  // stopped: the checkpoints hold the progress
  }
  result.complete = true;
  Curves& c = result.curves;
  c.scenario = fs::path(o.scenario).filename().string();
  const Model& first = result.trials.front().model;
  c.kernel = first.basis.kernel;
  c.label = o.label.empty() ? std::get<std::string>(first.provenance.at("scenario_name")) + " " + c.kernel
                            : o.label;
  c.columns = result.trials.front().columns;
  c.score_metrics = result.trials.front().score_metrics;
  c.headline_metrics = result.trials.front().headline_metrics;
  c.success_metric = result.trials.front().success_metric;
  c.summary = result.trials.front().summary;
  if (o.random_policy_episodes > 0) random_policy_level(o, c);
  for (int t = 0; t < o.trials; ++t) {
    const TrialResult& tr = result.trials[static_cast<std::size_t>(t)];
    c.seeds.push_back(o.seed + static_cast<std::uint64_t>(t));
    c.trials.push_back(tr.curve);
    write_model_file((fs::path(o.out) / trial_name(t, ".h5")).string(), tr.model);
  }
  result.best_trial = best_trial(c);
  if (o.validation_episodes > 0) validate(o, result);
  write_model_file((fs::path(o.out) / "model.h5").string(),
                   result.trials[static_cast<std::size_t>(result.best_trial)].model);
  write_curves((fs::path(o.out) / "curves.h5").string(), c);
  return result;
}

}  // namespace fsrl::trainer
