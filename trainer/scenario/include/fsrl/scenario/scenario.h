#pragma once
/// @file
/// A scenario: one Lua 5.3 file that declares the state model, the agents, the decision timing,
/// the learning parameters and the basis, and defines reset, features, reward and terminal
/// (docs/scenario-api.md). Loading checks every declaration strictly; every value a function
/// returns is checked on every call. Errors name the key, the file and the line (ScriptError).
///
/// Thread safety: one Scenario per thread (each has its own Lua state). Not real-time.

#include <cstdint>
#include <map>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "fsrl/model.h"
#include "fsrl/learning/environment.h"
#include "fsrl/learning/metrics.h"
#include "fsrl/learning/oracle.h"
#include "fsrl/scenario/lua_sandbox.h"
#include "fsrl/learning/problem.h"
#include "fsrl/learning/rng.h"
#include "fsrl/learning/task.h"

namespace fsrl::trainer {

/// A per-episode metric the scenario reports (metrics { metric { ... } }): the value
/// episode_metrics(obs, event) returns for it at the end of each episode.
struct MetricSpec {
  std::string name;
  std::string unit;  ///< e.g. "%", "m"; may be empty
  /// How episodes summarise it: their mean, or a rate (each episode 0 or 1, a boolean in Lua;
  /// its mean is the share of episodes where it held).
  enum class Summary { kMean, kRate };
  Summary summary = Summary::kMean;
};

/// What a scenario declares: the learning problem and where it runs.
struct ScenarioSpec : LearningProblem {
  std::string file;         ///< as given to load()
  std::string name;
  /// One line for plot titles and tables, e.g. a reward's parameters ("K = 500, ..."): clean
  /// text (fsrl/text.h) of at most 256 bytes, as every declared string. Empty if not declared.
  std::string summary;
  std::string environment;  ///< a registered environment (environment.h)
  double decision_period = 0;  ///< seconds; 0: once per gait half-step
  /// The environment's own settings (scenario { world = { name = value } }), sorted by name;
  /// the environment checks them (environment.h: WorldSettings).
  std::vector<std::pair<std::string, double>> world;
  EnvironmentOptions environment_options() const { return {decision_period, world}; }
  std::string hash;  ///< FNV-1a 64 of the script and the modules it imported, hex
  /// The scenario's own metrics (after the environment's, in this order), and, where declared
  /// (`declares_ranking`), the metrics that rank trials (`score`, lower is better), head the
  /// tables (`headline`) and mark a success (`success`): these replace the environment's. They
  /// may name the environment's metrics as well as the scenario's (checked by bind()).
  std::vector<MetricSpec> metrics;
  bool declares_ranking = false;
  std::vector<std::string> score_metrics, headline_metrics;
  std::string success_metric;
  /// Noise the world does not give (noise { ... }, optional): the walk's speed and the
  /// perception, drawn from a generator seeded per episode from the start's (an episode's noise
  /// follows from the run's seed).
  struct Noise {
    /// agent -> b in (0, 1): its command times 1 + walk_sd * z clamped to [1 - b, 1 + b], one
    /// z ~ N(0, 1) per step shared by the agents (Environment::step gets the noisy command).
    std::vector<std::pair<std::string, double>> walk;
    double walk_sd = 0;
    /// p in [0, 0.5): every continuous feature times 1 + u, one u ~ U(-p, p) per state.
    double perception = 0;
  } noise;
  /// Limits the walk obeys that the world does not (actuation { ... }, optional).
  struct Actuation {
    /// agent -> the most its command changes from one step to the next, in the agent's unit
    /// (> 0): the command walked is the last one walked plus the change asked for, clamped to
    /// that (the authors' dribbling prototype's acceleration limits, Episode.m's maxDeltaV),
    /// before the walk noise; an episode starts from rest.
    std::vector<std::pair<std::string, double>> max_change;
  } actuation;
  /// What the command line set over the script's own declarations (Scenario::load's
  /// overrides, "section.key=value"), in order; part of `hash`.
  std::vector<std::string> overrides;
};

/// The Lua implementation of a Task (task.h), with the metrics it declares (EpisodeMetrics:
/// the script's episode_metrics(obs, event), checked on every call).
class Scenario final : public Task, private EpisodeMetrics {
 public:
  /// Runs `path` in a sandbox and checks its declarations.
  /// @throws ScriptError naming the file, line and key.
  /// `overrides` ("section.key=value", section one of scenario, basis, learning, noise) replace or add
  /// that key in the script's declaration of the section, before it is checked, as if the
  /// script had written it (the value is a number if it reads as one, true or false a boolean,
  /// else a string); the hash covers them, so a resume with other overrides is refused.
  /// @throws ScriptError for an override that is malformed, names another section, or a
  /// section the script does not declare (and for what the declaration then refuses).
  static std::unique_ptr<Scenario> load(const std::string& path, const SandboxLimits& limits = {},
                                        const std::vector<std::string>& overrides = {});
  ~Scenario();

  const ScenarioSpec& spec() const { return spec_; }

  /// Checks that the agents set exactly the environment's outputs, in units it knows, and
  /// records the unit factors. @throws ScriptError naming the agent and its line.
  void bind(const Environment& env);

  /// Calls the script's reset(rng, world) and starts the episode in `env` with what it returns.
  void reset(Rng& rng, Environment& env) override;
  /// The declared walk noise on the step's command (spec().noise; nothing without one).
  void actuate(std::span<double> command) override;
  /// Refreshes the observation and event tables from `env`, and obs.requested: each output's
  /// command as the agents asked for it at the last step (SI; 0 after reset), before actuate().
  void observe(const Environment& env) override;
  /// The Lua function features(obs): one value per state dimension, finite, discrete ones integers in range.
  void state(std::span<double> state) override;
  /// reward(obs, event): a finite number for every agent, or (decentralized) a table of one
  /// finite number per agent keyed by the agents' names (docs/scenario-api.md). `per_agent`
  /// has one entry (it gets the agents' mean) or one per agent, in the learner's agent order
  /// (the environment's outputs, as bind() orders them).
  /// @throws ScriptError naming the function, the agent and what it returned.
  double reward(std::span<double> per_agent) override;
  /// terminal(obs, event): a boolean.
  bool terminal() override;
  /// The scenario's metrics (nullptr if it declares none): their values are what
  /// episode_metrics(obs, event) returns now, a table of exactly the declared names, each a
  /// finite number (magnitude at most 1e9) or, for a rate, a boolean or 0 or 1.
  /// @throws ScriptError naming the function, the metric and what it returned.
  const EpisodeMetrics* episode_metrics() const override {
    return spec_.metrics.empty() && !spec_.declares_ranking ? nullptr : this;
  }

  /// The script's own controller, where it defines `oracle(obs, event)` (docs/scenario-api.md):
  /// one candidate whose chooser calls oracle_command; nullptr if the script defines none.
  /// It refers to this scenario, which must outlive it, and is meant for evaluate --oracle,
  /// where it replaces the environment's oracle.
  const Oracle* oracle() const { return oracle_ ? scripted_.get() : nullptr; }
  /// oracle(obs, event) now: a table of one number per agent, keyed by the agents' names, in
  /// the agents' units; written into `command` in SI, in the environment's output order (bind()
  /// must have run), each clamped to its agent's range of action values.
  /// @throws ScriptError naming the agent and what the function returned.
  void oracle_command(std::span<double> command);
  /// Whether the script defines `highlight(obs, event)`: what the pictures shade (e.g. the
  /// dribbling's fault state).
  bool has_highlight() const { return highlight_ != 0; }
  /// highlight(obs, event) now: the name of what holds (clean text of at most 40 bytes), or ""
  /// where it returns false or nil (or the script defines no highlight).
  /// @throws ScriptError naming what it returned otherwise.
  std::string highlight();
  Sandbox& sandbox() { return *sandbox_; }

  struct Declarations;  ///< what the declaration functions collect (public for their callbacks)

 private:
  Scenario() = default;
  void call_function(int ref, const char* name, int nargs);
  // The script's function `ref` called with (obs, event): its one result left on the stack.
  void call_on_step(int ref, const char* name);
  // EpisodeMetrics (the script's episode_metrics; const as the interface, the Lua state is the
  // scenario's own mutable part).
  std::vector<std::string> metric_names() const override;
  void metrics(std::span<double> out) const override;
  std::vector<std::string> score_metrics() const override { return spec_.score_metrics; }
  std::vector<std::string> headline_metrics() const override { return spec_.headline_metrics; }
  std::string success_metric() const override { return spec_.success_metric; }
  std::string where(int ref, const char* name) const;
  std::string agent_names() const;
  int agent_line(const std::string& name) const;  // where agent `name` is declared
  void check_observes() const;
  ScenarioSpec spec_;
  std::unique_ptr<Sandbox> sandbox_;
  std::unique_ptr<Declarations> decl_;
  // Registry references of the script's functions (0: not defined) and of the reused tables.
  int reset_ = 0, features_ = 0, reward_ = 0, terminal_ = 0, metrics_ = 0, oracle_ = 0, highlight_ = 0;
  int obs_ = 0, event_ = 0, world_ = 0, rng_ = 0;
  std::map<int, std::string> where_;  // "file:line: name" of each function, by its reference
  std::unique_ptr<Oracle> scripted_;  // oracle()'s object
  // The declared noise: its generator (seeded at each reset) and the walk's bound per output.
  Rng noise_rng_{0};
  std::vector<double> walk_bounds_;
  // The declared actuation limits per output (SI, 0: none), the command last walked and the one
  // last asked for (before the limits and the noise: obs.requested).
  std::vector<double> max_change_, walked_, requested_;
};

/// FNV-1a 64 of `bytes` as 16 hex digits.
std::string fnv1a_hex(const std::string& bytes);

}  // namespace fsrl::trainer
