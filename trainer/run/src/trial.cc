#include "fsrl/run/trial.h"

#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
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
#include "fsrl/learning/metrics.h"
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

std::vector<std::string> curve_columns(const EpisodeMetrics& metrics) {
  std::vector<std::string> columns = {"return", "decisions", "epsilon"};
  for (const auto& m : metrics.metric_names()) columns.push_back(m);
  return columns;
}

namespace {

// One trial's parts, in the order a run uses them: opening the scenario, its world and the
// learner (the constructor); resuming from a checkpoint; training episode after episode, with
// checkpoints and intermediate models; the model with its golden examples and provenance.
class Trial {
 public:
  explicit Trial(const TrialOptions& o) : o_(o), t_start_(Clock::now()) {
    if (o.models_every > 0 && o.models_prefix.empty()) {
      throw Error("trial: models_every = " + std::to_string(o.models_every) +
                  " needs models_prefix, where the intermediate models go");
    }
    SandboxLimits limits = o.limits;
    if (!limits.stop) limits.stop = o.stop;
    scenario_ = Scenario::load(o.scenario, limits, o.overrides);
    if (!o.scenario_hash.empty() && scenario_->spec().hash != o.scenario_hash) {
      throw Error(o.scenario + ": the scenario changed since the run started (hash " + o.scenario_hash +
                  ", now " + scenario_->spec().hash + "): every trial of a run trains on the same sources");
    }
    env_ = make_environment(scenario_->spec().environment, scenario_->spec().environment_options());
    scenario_->bind(*env_);
    metrics_ = std::make_unique<JoinedMetrics>(metrics_of(*env_), scenario_->episode_metrics());
    spec_ = scenario_->spec();
    if (!o.kernel.empty()) spec_.basis.kernel = o.kernel;
    episodes_ = o.episodes > 0 ? o.episodes : spec_.learning.episodes;
    plugin_ = BasisPlugin::find(spec_.basis.kernel);
    plugin_hash_ = file_hash(plugin_->path());
    learner_ = std::make_unique<Learner>(spec_, plugin_);
    result_.episodes = episodes_;
    result_.columns = curve_columns(*metrics_);
    result_.score_metrics = metrics_->score_metrics();
    result_.headline_metrics = metrics_->headline_metrics();
    result_.success_metric = metrics_->success_metric();
    result_.summary = spec_.summary;
  }

  // Continues from the trial's checkpoint, if there is one and resuming was asked for.
  // @throws Error if the checkpoint is of another scenario, plugin, kernel, seed or plan.
  void resume() {
    if (!o_.resume || o_.checkpoint.empty() || !std::filesystem::exists(o_.checkpoint)) return;
    const Checkpoint c = read_checkpoint(o_.checkpoint);
    auto refuse = [&](const std::string& what) {
      throw Error(o_.checkpoint + ": cannot resume: " + what +
                  " (use another output folder, or train without --resume to start over)");
    };
    if (c.scenario_hash != spec_.hash) {
      refuse("the scenario changed (hash " + c.scenario_hash + ", now " + spec_.hash + ")");
    }
    if (c.plugin_hash != plugin_hash_) refuse("the basis plugin '" + plugin_->path() + "' changed");
    if (c.kernel != spec_.basis.kernel) refuse("it was trained with kernel " + c.kernel);
    if (c.seed != o_.seed) refuse("it was trained with seed " + std::to_string(c.seed));
    if (c.episodes != episodes_) refuse("it plans " + std::to_string(c.episodes) + " episodes");
    if (c.columns != result_.columns || c.weights.size() != learner_->weights().size()) {
      refuse("its layout does not fit");
    }
    learner_->weights() = c.weights;
    start_rng_.restore(c.rng_start);
    explore_rng_.restore(c.rng_explore);
    first_ = c.next_episode;
    if (c.recent.size() % spec_.state.size() != 0) refuse("its recent states do not fit");
    for (std::size_t i = 0; i < c.recent.size(); i += spec_.state.size()) {
      recent_.emplace_back(c.recent.begin() + static_cast<std::ptrdiff_t>(i),
                           c.recent.begin() + static_cast<std::ptrdiff_t>(i + spec_.state.size()));
    }
    for (std::int64_t e = 0; e < first_; ++e) {
      result_.curve.emplace_back(c.curve.begin() + e * static_cast<std::ptrdiff_t>(c.columns.size()),
                                 c.curve.begin() + (e + 1) * static_cast<std::ptrdiff_t>(c.columns.size()));
    }
  }

  // Trains the remaining episodes; stops early, with a checkpoint, when a stop is requested.
  TrialResult train() {
    std::vector<double> metrics(metrics_->metric_names().size());
    SarsaChooser chooser(*learner_, explore_rng_);
    EpisodeTimes times;
    EpisodeHooks hooks;
    hooks.times = &times;
    hooks.on_state = [&](std::span<const double> s) {  // the last distinct states
      if (!recent_.empty() && std::equal(s.begin(), s.end(), recent_.back().begin(), recent_.back().end())) return;
      recent_.emplace_back(s.begin(), s.end());
      if (recent_.size() > kGolden) recent_.erase(recent_.begin());
    };
    open_progress();
    for (std::int64_t ep = first_; ep < episodes_; ++ep) {
      if (o_.stop && o_.stop->load()) {
        save(ep);
        result_.seconds_total = seconds_since(t_start_);
        return std::move(result_);
      }
      // The curves' "epsilon" column: the rate of epsilon-greedy, or softmax's temperature.
      const bool softmax = spec_.learning.selection == LearningParams::Selection::kSoftmax;
      const double epsilon = softmax ? softmax_temperature(spec_.learning, ep, episodes_)
                                     : exploration_rate(spec_.learning, ep, episodes_);
      chooser.set_exploration(epsilon);
      const EpisodeResult episode = run_episode(*scenario_, *env_, chooser, start_rng_, spec_.state.size(), hooks);
      metrics_->metrics(metrics);
      std::vector<double> row = {episode.ret, static_cast<double>(episode.decisions), epsilon};
      row.insert(row.end(), metrics.begin(), metrics.end());
      result_.curve.push_back(row);
      log_progress(ep, row);
      result_.decisions += episode.decisions;
      if (o_.on_episode) o_.on_episode(ep, row);
      // The intermediate model before the checkpoint: a trial killed between the two writes
      // resumes from the checkpoint before and writes the same model again.
      if (o_.models_every > 0 && (ep + 1) % o_.models_every == 0 && ep + 1 < episodes_) {
        Model model = current_model();
        model.provenance["trained_episodes"] = ep + 1;
        write_model_file(intermediate_model_path(o_.models_prefix, ep + 1), model);
      }
      if (o_.checkpoint_every > 0 && (ep + 1) % o_.checkpoint_every == 0 && ep + 1 < episodes_) {
        save(ep + 1);
      }
    }
    save(episodes_);  // resuming a finished trial rebuilds its outputs without training again
    result_.model = current_model();
    result_.complete = true;
    result_.seconds_sim = times.environment;
    result_.seconds_lua = times.task;
    result_.seconds_learning = times.chooser;
    result_.seconds_total = seconds_since(t_start_);
    return std::move(result_);
  }

 private:
  struct CloseFile {
    void operator()(std::FILE* f) const { std::fclose(f); }
  };

  // progress.csv from the start: the header and the curve so far (a resumed trial's checkpoint).
  void open_progress() {
    if (o_.progress_csv.empty()) return;
    progress_.reset(std::fopen(o_.progress_csv.c_str(), "w"));
    if (!progress_) throw Error(o_.progress_csv + ": cannot write: " + std::strerror(errno));
    std::string header = "episode";
    for (const std::string& c : result_.columns) header += "," + c;
    std::fprintf(progress_.get(), "%s\n", header.c_str());
    for (std::size_t e = 0; e < result_.curve.size(); ++e) log_progress(static_cast<std::int64_t>(e), result_.curve[e]);
  }

  void log_progress(std::int64_t episode, const std::vector<double>& row) {
    if (!progress_) return;
    std::fprintf(progress_.get(), "%lld", static_cast<long long>(episode));
    for (const double v : row) std::fprintf(progress_.get(), ",%.17g", v);
    std::fputc('\n', progress_.get());
    std::fflush(progress_.get());
  }

  // The checkpoint of the trial before episode `next`.
  void save(std::int64_t next) const {
    if (o_.checkpoint.empty()) return;
    Checkpoint c;
    c.scenario_hash = spec_.hash;
    c.plugin_hash = plugin_hash_;
    c.kernel = spec_.basis.kernel;
    c.seed = o_.seed;
    c.episodes = episodes_;
    c.next_episode = next;
    c.rng_start = start_rng_.save();
    c.rng_explore = explore_rng_.save();
    c.weights = learner_->weights();
    c.columns = result_.columns;
    for (const auto& row : result_.curve) c.curve.insert(c.curve.end(), row.begin(), row.end());
    for (const auto& s : recent_) c.recent.insert(c.recent.end(), s.begin(), s.end());
    write_checkpoint(o_.checkpoint, c);
  }

  // The model: the learner's weights, its own Q-values for the last states it decided on.
  Model current_model() const {
    Model model = learner_->model();
    Learner::Step probe = learner_->make_step();
    for (const auto& s : recent_) {
      learner_->evaluate(s, probe);
      learner_->greedy(probe);  // the runtime's rule, what the model decides
      model.golden.states.insert(model.golden.states.end(), s.begin(), s.end());
      for (std::size_t k = 0; k < learner_->num_agents(); ++k) {
        const std::span<const float> q = learner_->q_values(probe, k);
        model.golden.q_values.insert(model.golden.q_values.end(), q.begin(), q.end());
      }
      model.golden.actions.insert(model.golden.actions.end(), probe.actions.begin(), probe.actions.end());
    }
    model.provenance = {
        {"scenario", std::filesystem::path(o_.scenario).filename().string()},
        {"scenario_name", spec_.name},
        {"scenario_hash", spec_.hash},
        {"kernel", spec_.basis.kernel},
        {"plugin_hash", plugin_hash_},
        {"seed", static_cast<std::int64_t>(o_.seed)},
        {"episodes", episodes_},
        {"decomposition", std::string(spec_.centralized ? "centralized" : "decentralized")},
        {"decision", spec_.decision_period > 0 ? std::to_string(spec_.decision_period) + " s"
                                               : std::string("half_step")},
        {"trainer", std::string("fsrl ") + FSRL_VERSION},
        {"date", creation_date()},
    };
    if (!spec_.world.empty()) {  // the environment's own settings the scenario declared
      std::string world;
      for (const auto& [name, value] : spec_.world) {
        char text[32];
        std::snprintf(text, sizeof text, "%.15g", value);  // as written, unless it needs all 17 digits
        if (std::strtod(text, nullptr) != value) std::snprintf(text, sizeof text, "%.17g", value);
        world += (world.empty() ? "" : " ") + name + "=" + text;
      }
      model.provenance["world"] = world;
    }
    if (!spec_.overrides.empty()) {
      std::string set;
      for (const auto& s : spec_.overrides) set += (set.empty() ? "" : " ") + s;
      model.provenance["overrides"] = set;
    }
    model.validate();
    return model;
  }

  const TrialOptions& o_;
  Clock::time_point t_start_;
  std::unique_ptr<Scenario> scenario_;
  std::unique_ptr<Environment> env_;
  ScenarioSpec spec_;
  std::int64_t episodes_ = 0;
  std::shared_ptr<const BasisPlugin> plugin_;
  std::string plugin_hash_;
  std::unique_ptr<Learner> learner_;
  std::unique_ptr<JoinedMetrics> metrics_;  // the environment's, then the scenario's
  TrialResult result_;
  Rng start_rng_{derive_seed(o_.seed, 0)}, explore_rng_{derive_seed(o_.seed, 1)};
  std::int64_t first_ = 0;
  std::vector<std::vector<double>> recent_;  // last distinct states, for the golden examples
  std::unique_ptr<std::FILE, CloseFile> progress_;  // progress_csv, while training
};

TrialResult run_trial_uninterrupted(const TrialOptions& o) {
  Trial trial(o);
  trial.resume();
  return trial.train();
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
