#pragma once
/// @file
/// An environment a task trains against (the in-walk kick world of sim/, the 3-D Mountain Car):
/// commands in SI units in, observations and events out, written into neutral records
/// (record.h) so that it knows nothing of Lua. The core below is what the episode loop
/// (episode.h) needs; what evaluation and runs may also use is optional, each part its own
/// interface, reached through the environment: per-episode metrics (metrics.h), pictures
/// (drawing.h) and a scripted controller that knows the world (oracle.h). Environments register
/// themselves by name (register_environment); make_environment builds one.
/// Thread safety: one Environment per trial; the registry may be read from any thread once
/// static initialisation is over.

#include <functional>
#include <memory>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "fsrl/learning/record.h"

namespace fsrl::trainer {

class EpisodeMetrics;  // metrics.h
class EpisodeDrawing;  // drawing.h
class Oracle;          // oracle.h

/// One command the environment takes, and the units an agent may declare for it.
struct OutputSpec {
  std::string name;                                    ///< e.g. "vx"
  std::vector<std::pair<std::string, double>> units;   ///< unit and its factor to SI
};

class Environment {
 public:
  virtual ~Environment() = default;
  virtual const std::vector<OutputSpec>& outputs() const = 0;
  /// The constant description of the world a task's reset may use.
  virtual void describe(RecordWriter& world) const = 0;
  /// Starts an episode from a start record.
  /// @throws ScriptError naming a bad or unknown key, fsrl::Error for a start the environment
  /// refuses (off its field, out of its ranges).
  virtual void reset(RecordReader& start) = 0;
  /// Runs one decision interval holding `command` (SI units, in outputs() order).
  virtual void step(std::span<const double> command) = 0;
  virtual void observe(RecordWriter& obs) const = 0;
  /// The events of the last step (empty after reset).
  virtual void events(RecordWriter& event) const = 0;
  /// True when the environment ends the episode whatever the task says (a time limit).
  virtual bool ended() const = 0;

  /// The optional parts, nullptr where the environment has none; each lives as long as the
  /// environment and reads its current episode.
  virtual const EpisodeMetrics* episode_metrics() const { return nullptr; }
  virtual EpisodeDrawing* drawing() { return nullptr; }
  virtual const Oracle* oracle() const { return nullptr; }
};

/// What a task asks of the environment it makes: the decision timing and the world's own
/// settings (a scenario's `scenario { world = { name = value } }`), each a finite number that
/// the environment checks and refuses by name if it does not know it.
struct EnvironmentOptions {
  double decision_period = 0;  ///< seconds; 0: the environment's own decision timing
  std::vector<std::pair<std::string, double>> world = {};  ///< name -> value, each name once
};

/// Reads the world settings an environment knows: take() each, then finish() refuses the rest.
/// Not thread-safe; one per factory call.
class WorldSettings {
 public:
  WorldSettings(std::string environment, const EnvironmentOptions& options);
  /// The setting `name` if given, else `fallback`.
  /// @throws ScriptError naming the setting and its range if the value lies outside [lo, hi].
  double take(const std::string& name, double fallback, double lo, double hi);
  /// @throws ScriptError naming a setting not taken and listing the ones this environment knows
  /// ("none" if it knows none).
  void finish() const;

 private:
  std::string environment_;
  const EnvironmentOptions& options_;
  std::vector<std::string> known_;
};

/// Builds an environment from the options (decision_period 0: its own decision timing).
/// @throws ScriptError for a timing the environment cannot do or a world setting it refuses.
using EnvironmentFactory = std::function<std::unique_ptr<Environment>(const EnvironmentOptions& options)>;

/// Registers `factory` under `name` (at static initialisation: `const bool registered =
/// register_environment(...)` in the environment's source). Returns true.
/// @throws fsrl::UsageError if the name is taken.
bool register_environment(const std::string& name, EnvironmentFactory factory);

/// The registered names, sorted.
std::vector<std::string> environment_names();

/// The environment registered as `name`.
/// @throws ScriptError for an unknown name (listing the known ones), a timing it cannot do or
/// a world setting it refuses.
std::unique_ptr<Environment> make_environment(const std::string& name, const EnvironmentOptions& options = {});

}  // namespace fsrl::trainer
