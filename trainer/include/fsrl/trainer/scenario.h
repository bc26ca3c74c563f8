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
#include "fsrl/trainer/environment.h"
#include "fsrl/trainer/lua_sandbox.h"
#include "fsrl/trainer/rng.h"

namespace fsrl::trainer {

/// Limits of a scenario's declarations, checked before anything is allocated from them (with
/// the model format's kMaxFeatures and kMaxWeights, fsrl/model.h), so a declaration can neither
/// exhaust the trainer's memory nor describe a model that no runtime would load.
inline constexpr std::size_t kMaxActions = 4096;        ///< values of one agent
inline constexpr std::size_t kMaxJointActions = 65536;  ///< actions of a centralized agent
inline constexpr std::size_t kMaxDeclarations = 256;    ///< continuous, discrete and agent calls

/// One action dimension: an output of the environment and the values an agent picks from, in
/// the declared unit.
struct ActionDim {
  std::string name;  ///< the environment's output it sets, e.g. "vx"
  std::string unit;  ///< e.g. "mm/s"
  std::vector<double> values;
  double to_si = 1;  ///< factor from `unit` to the environment's SI unit (set by bind())
};

/// Sarsa(lambda) parameters; the defaults are the paper's Table 2.
struct LearningParams {
  double alpha = 0.1;
  double gamma = 0.99;
  double lambda = 0.9;
  double decay = 15;            ///< epsilon = exp(-decay * episode / episodes)
  bool accumulating = false;    ///< traces: replacing (default) or accumulating
  double trace_cutoff = 1e-3;   ///< traces below this are dropped (kept sparse)
  std::int64_t episodes = 1500;
};

struct ScenarioSpec {
  std::string file;         ///< as given to load()
  std::string name;
  std::string environment;  ///< "inwalk_kick" or "mountain_car_3d"
  double decision_period = 0;  ///< seconds; 0: once per gait half-step
  std::vector<StateDim> state;
  BasisSpec basis{"epanechnikov", 0.5, 3.0, true};
  bool centralized = false;               ///< one agent over the joint actions
  std::vector<ActionDim> actions;         ///< one per output
  /// Centralized: the joint action table, one row of values (declared units) per action; by
  /// default the product of the action dimensions' values.
  std::vector<std::vector<double>> joint_actions;
  LearningParams learning;
  std::string hash;  ///< FNV-1a 64 of the script and the modules it imported, hex
};

class Scenario {
 public:
  /// Runs `path` in a sandbox and checks its declarations.
  /// @throws ScriptError naming the file, line and key.
  static std::unique_ptr<Scenario> load(const std::string& path, const SandboxLimits& limits = {});
  ~Scenario();

  const ScenarioSpec& spec() const { return spec_; }

  /// Checks that the agents set exactly the environment's outputs, in units it knows, and
  /// records the unit factors. @throws ScriptError naming the agent and its line.
  void bind(const Environment& env);

  /// Calls reset(rng, world) and starts the episode in `env` with what it returns.
  void reset(Rng& rng, Environment& env);
  /// Refreshes the observation and event tables from `env`: call after reset and every step,
  /// before features / reward / terminal.
  void observe(const Environment& env);
  /// features(obs): one value per state dimension, finite, discrete ones integers in range.
  void features(std::span<double> state);
  /// reward(obs, event): a finite number.
  double reward();
  /// terminal(obs, event): a boolean.
  bool terminal();

  Sandbox& sandbox() { return *sandbox_; }

  struct Declarations;  ///< what the declaration functions collect (public for their callbacks)

 private:
  Scenario() = default;
  void call_function(int ref, const char* name, int nargs);
  std::string where(int ref, const char* name) const;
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
