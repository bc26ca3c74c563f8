#pragma once
/// @file
/// A scenario: one Lua 5.3 file that declares the state model, the agents, the decision timing,
/// the learning parameters and the basis, and defines reset, features, reward and terminal
/// (docs/scenario-api.md). Loading checks every declaration strictly; every value a function
/// returns is checked on every call. Errors name the key, the file and the line (ScriptError).
///
/// Thread safety: one Scenario per thread (each has its own Lua state). Not real-time.

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "fsrl/model.h"
#include "fsrl/learning/environment.h"
#include "fsrl/scenario/lua_sandbox.h"
#include "fsrl/learning/problem.h"
#include "fsrl/learning/rng.h"
#include "fsrl/learning/task.h"

namespace fsrl::trainer {

/// What a scenario declares: the learning problem and where it runs.
struct ScenarioSpec : LearningProblem {
  std::string file;         ///< as given to load()
  std::string name;
  /// One line for plot titles and tables, e.g. a reward's parameters ("K = 500, ..."): clean
  /// text (fsrl/text.h) of at most 256 bytes, as every declared string. Empty if not declared.
  std::string summary;
  std::string environment;  ///< a registered environment (environment.h)
  double decision_period = 0;  ///< seconds; 0: once per gait half-step
  std::string hash;  ///< FNV-1a 64 of the script and the modules it imported, hex
};

/// The Lua implementation of a Task (task.h).
class Scenario final : public Task {
 public:
  /// Runs `path` in a sandbox and checks its declarations.
  /// @throws ScriptError naming the file, line and key.
  static std::unique_ptr<Scenario> load(const std::string& path, const SandboxLimits& limits = {});
  ~Scenario();

  const ScenarioSpec& spec() const { return spec_; }

  /// Checks that the agents set exactly the environment's outputs, in units it knows, and
  /// records the unit factors. @throws ScriptError naming the agent and its line.
  void bind(const Environment& env);

  /// Calls the script's reset(rng, world) and starts the episode in `env` with what it returns.
  void reset(Rng& rng, Environment& env) override;
  /// Refreshes the observation and event tables from `env`.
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

  Sandbox& sandbox() { return *sandbox_; }

  struct Declarations;  ///< what the declaration functions collect (public for their callbacks)

 private:
  Scenario() = default;
  void call_function(int ref, const char* name, int nargs);
  std::string where(int ref, const char* name) const;
  std::string agent_names() const;
  int agent_line(const std::string& name) const;  // where agent `name` is declared
  void check_observes() const;
  ScenarioSpec spec_;
  std::unique_ptr<Sandbox> sandbox_;
  std::unique_ptr<Declarations> decl_;
  int reset_ = 0, features_ = 0, reward_ = 0, terminal_ = 0;  // registry references
  int obs_ = 0, event_ = 0, world_ = 0, rng_ = 0;
  std::vector<std::string> where_;  // "file:line: name" of each function, by ref order
};

/// FNV-1a 64 of `bytes` as 16 hex digits.
std::string fnv1a_hex(const std::string& bytes);

}  // namespace fsrl::trainer
