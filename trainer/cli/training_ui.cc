#include "training_ui.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <thread>
#include <unistd.h>

#include "fsrl/learning/environment.h"
#include "fsrl/learning/metrics.h"
#include "fsrl/scenario/scenario.h"
#include "progress.h"

namespace fsrl::trainer::cli {
namespace {

std::atomic<bool> g_stop{false};
std::atomic<bool> g_said{false};
std::string g_stop_line;  // written at the first signal; set before the handlers are

void on_signal(int) {
  g_stop.store(true);
  if (!g_stop_line.empty() && !g_said.exchange(true)) {
    // write(2) is async-signal-safe; the text was made before the handler was installed.
    const ssize_t ignored = ::write(STDERR_FILENO, g_stop_line.data(), g_stop_line.size());
    (void)ignored;
  }
}

// A word of a command line as a POSIX shell reads it back.
std::string shell_word(const std::string& w) {
  if (!w.empty() && w.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_-./=:,+@%") ==
                        std::string::npos) {
    return w;
  }
  std::string q = "'";
  for (const char c : w) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

}  // namespace

void exit_stuck(int exit_code, const char* message) {
  std::fprintf(stderr, "%s\n", message);
  std::fflush(stderr);
  _exit(exit_code);
}

SandboxLimits cli_limits() {
  SandboxLimits limits;
  limits.on_stuck = exit_stuck;
  return limits;
}

std::string resume_command(int argc, char** argv) {
  std::string command;
  bool resumes = false;
  for (int i = 0; i < argc; ++i) {
    const std::string w = argv[i];
    if (w == "--overwrite") continue;  // resuming keeps what the run has
    resumes = resumes || w == "--resume";
    command += (command.empty() ? "" : " ") + shell_word(w);
  }
  return resumes ? command : command + " --resume";
}

void install_stop_handlers(const std::string& say_at_stop) {
  g_stop_line = say_at_stop.empty() ? std::string() : say_at_stop + "\n";
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
}

const std::atomic<bool>& stop_requested() { return g_stop; }

// The columns a run's progress and tables show: the environment's headline metrics, else the
// return and the decisions.
std::vector<std::string> headline(const std::vector<std::string>& headline_metrics) {
  if (!headline_metrics.empty()) return headline_metrics;
  return {"return", "decisions"};
}

ScenarioColumns columns_of(const std::string& scenario, const std::vector<std::string>& overrides) {
  auto s = Scenario::load(scenario, cli_limits(), overrides);
  const auto env = make_environment(s->spec().environment, s->spec().environment_options());
  s->bind(*env);
  const JoinedMetrics metrics(metrics_of(*env), s->episode_metrics());
  return {curve_columns(metrics), metrics.headline_metrics()};
}

static std::int64_t episodes_of(const RunOptions& o) {
  return o.episodes > 0 ? o.episodes : Scenario::load(o.scenario, cli_limits(), o.overrides)->spec().learning.episodes;
}

// Runs one training with progress and Ctrl-C handling; returns false if interrupted.
bool train_with_progress(const RunOptions& options, bool quiet, RunResult& result) {
  const ScenarioColumns columns = columns_of(options.scenario, options.overrides);
  Progress progress(options.trials, episodes_of(options), columns.columns,
                    headline(columns.headline_metrics), quiet);
  RunOptions o = options;
  o.stop = &g_stop;
  o.limits = cli_limits();
  o.on_episode = [&](int t, std::int64_t ep, const std::vector<double>& row) { progress.episode(t, ep, row); };
  std::atomic<bool> done{false};
  std::thread painter([&] {
    while (!done) {
      progress.draw();
      for (int i = 0; i < 5 && !done; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
  });
  try {
    result = run_training(o);
  } catch (...) {
    done = true;
    painter.join();
    throw;
  }
  done = true;
  painter.join();
  progress.draw(true);
  return result.complete;
}

void print_run_summary(const RunResult& r, const std::string& out) {
  const Curves& c = r.curves;
  const std::size_t n = c.episodes();
  const std::size_t tail = std::max<std::size_t>(1, n / 10);
  std::printf("\n%-6s %-10s", "trial", "seed");
  const auto shown = headline(c.headline_metrics);
  const bool validated = !r.validation_score.empty();
  for (const auto& s : shown) std::printf(" %16s", s.c_str());
  if (validated) {
    for (const auto& s : c.headline_metrics) std::printf(" %16s", ("valid. " + s).c_str());
  }
  std::printf("   (training: mean of the last %zu episodes%s)\n", tail,
              validated ? "; validation: greedy, through the runtime" : "");
  for (std::size_t t = 0; t < c.trials.size(); ++t) {
    std::printf("%-6zu %-10llu", t + 1, static_cast<unsigned long long>(c.seeds[t]));
    for (const auto& s : shown) {
      const int col = c.column(s);
      std::printf(" %16.3f", c.trial_mean(t, col, n - tail, n));
    }
    if (validated) {
      for (const double v : r.validation_headline[t]) std::printf(" %16.3f", v);
    }
    std::printf("%s\n", static_cast<int>(t) == r.best_trial ? "   <- model.h5" : "");
  }
  double sim = 0, lua = 0, learn = 0, total = 0;
  std::int64_t decisions = 0;
  for (const auto& t : r.trials) {
    sim += t.seconds_sim, lua += t.seconds_lua, learn += t.seconds_learning, total += t.seconds_total;
    decisions += t.decisions;
  }
  if (total > 0 && decisions > 0) {
    std::printf("\ntime in trials: %.1f s (simulation %.0f %%, Lua %.0f %%, learning %.0f %%, other %.0f %%); "
                "%.2f us Lua and %.2f us learning per decision; wall %.1f s on %d thread%s\n",
                total, 100 * sim / total, 100 * lua / total, 100 * learn / total,
                100 * (total - sim - lua - learn) / total, 1e6 * lua / static_cast<double>(decisions),
                1e6 * learn / static_cast<double>(decisions), r.seconds, r.threads, r.threads == 1 ? "" : "s");
  }
  std::printf("wrote %s/model.h5, trial-*.h5, curves.h5\n", out.c_str());
}

}  // namespace fsrl::trainer::cli
