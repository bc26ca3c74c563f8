#pragma once
/// @file
/// A built-in environment a scenario trains against: the in-walk kick world (sim/) or the 3-D
/// Mountain Car. It turns the host's view (commands in SI units, episode metrics) into the
/// script's view (observation and event tables) and back.
/// Thread safety: one Environment per trial.

#include <memory>
#include <span>
#include <string>
#include <vector>

#include "fsrl/trainer/lua_table.h"

namespace fsrl::trainer {

/// One command the environment takes, and the units an agent may declare for it.
struct OutputSpec {
  std::string name;                                    ///< e.g. "vx"
  std::vector<std::pair<std::string, double>> units;   ///< unit and its factor to SI
};

class Environment {
 public:
  virtual ~Environment() = default;
  virtual const std::vector<OutputSpec>& outputs() const = 0;
  /// The constant `world` argument of the script's reset().
  virtual void describe(TableWriter& world) const = 0;
  /// Starts an episode from the table the script's reset() returned.
  /// @throws ScriptError naming a bad or unknown key.
  virtual void reset(TableReader& start) = 0;
  /// Runs one decision interval holding `command` (SI units, in outputs() order).
  virtual void step(std::span<const double> command) = 0;
  virtual void observe(TableWriter& obs) const = 0;
  /// The events of the last step (empty after reset).
  virtual void events(TableWriter& event) const = 0;
  /// True when the environment ends the episode whatever the script says (a time limit).
  virtual bool ended() const = 0;
  /// Names of the per-episode metrics it reports (curves), and their values now.
  virtual std::vector<std::string> metric_names() const = 0;
  virtual void metrics(std::span<double> out) const = 0;
};

/// The environment a scenario names ("inwalk_kick", "mountain_car_3d"); `decision_period` 0
/// means one decision per gait half-step (the kick only).
/// @throws ScriptError for an unknown name or a timing the environment cannot do.
std::unique_ptr<Environment> make_environment(const std::string& name, double decision_period);

}  // namespace fsrl::trainer
