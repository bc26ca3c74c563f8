#include "fsrl/trainer/training_run.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <mutex>
#include <thread>

#include "fsrl/model_file.h"

namespace fsrl::trainer {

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

RunResult run_training(const RunOptions& o) {
  namespace fs = std::filesystem;
  const auto t0 = std::chrono::steady_clock::now();
  fs::create_directories(fs::path(o.out) / "checkpoints");
  RunResult result;
  result.trials.resize(static_cast<std::size_t>(o.trials));
  std::atomic<int> next{0};
  std::atomic<bool> failed{false};
  std::exception_ptr error;
  std::mutex mutex;
  auto work = [&] {
    for (int t = next++; t < o.trials && !failed; t = next++) {
      TrialOptions to;
      to.scenario = o.scenario;
      to.seed = o.seed + static_cast<std::uint64_t>(t);
      to.episodes = o.episodes;
      to.kernel = o.kernel;
      char name[32];
      std::snprintf(name, sizeof name, "trial-%02d.ckpt.h5", t + 1);
      to.checkpoint = (fs::path(o.out) / "checkpoints" / name).string();
      to.checkpoint_every = o.checkpoint_every;
      to.resume = o.resume;
      to.stop = o.stop;
      to.limits = o.limits;
      to.on_episode = [&, t](std::int64_t ep, const std::vector<double>& row) {
        if (o.on_episode) o.on_episode(t, ep, row);
      };
      try {
        result.trials[static_cast<std::size_t>(t)] = run_trial(to);
      } catch (...) {
        std::lock_guard<std::mutex> lock(mutex);
        if (!error) error = std::current_exception();
        failed = true;
      }
    }
  };
  std::vector<std::thread> pool;
  for (int j = 0; j < std::max(1, std::min(o.jobs, o.trials)); ++j) pool.emplace_back(work);
  for (auto& th : pool) th.join();
  if (error) std::rethrow_exception(error);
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
  for (int t = 0; t < o.trials; ++t) {
    const TrialResult& tr = result.trials[static_cast<std::size_t>(t)];
    c.seeds.push_back(o.seed + static_cast<std::uint64_t>(t));
    c.trials.push_back(tr.curve);
    char name[32];
    std::snprintf(name, sizeof name, "trial-%02d.h5", t + 1);
    write_model_file((fs::path(o.out) / name).string(), tr.model);
  }
  result.best_trial = best_trial(c);
  write_model_file((fs::path(o.out) / "model.h5").string(),
                   result.trials[static_cast<std::size_t>(result.best_trial)].model);
  write_curves((fs::path(o.out) / "curves.h5").string(), c);
  return result;
}

}  // namespace fsrl::trainer
