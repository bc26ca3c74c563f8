#pragma once
/// @file
/// An environment a task trains against (the in-walk kick world of sim/, the 3-D Mountain Car):
/// commands in SI units in, observations, events and per-episode metrics out, written into
/// neutral records (record.h) so that it knows nothing of Lua. Environments register themselves
/// by name (register_environment); make_environment builds one.
/// Thread safety: one Environment per trial; the registry may be read from any thread once
/// static initialisation is over.

#include <functional>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "fsrl/learning/record.h"

namespace fsrl::trainer {

class Chooser;  // episode.h

/// The range of one command, in SI units.
struct CommandRange {
  double min = 0, max = 0;
};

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
  /// Names of the per-episode metrics it reports (curves, evaluation), and their values now.
  virtual std::vector<std::string> metric_names() const = 0;
  virtual void metrics(std::span<double> out) const = 0;
  /// The metrics that rank trials (the best trial's model becomes a run's model.h5): the sum of
  /// their means over the last tenth of the episodes, lower is better. Empty: the return,
  /// higher is better.
  virtual std::vector<std::string> score_metrics() const { return {}; }
  /// The metrics progress bars and tables show. Empty: the return and the decisions.
  virtual std::vector<std::string> headline_metrics() const { return {}; }

  /// Pictures, for environments that can draw an episode (the kick: top-down SVG). While
  /// recording, each episode is recorded from its reset; picture() draws the last one.
  virtual bool can_draw() const { return false; }
  virtual void set_recording(bool /*on*/) {}
  /// The last recorded episode as SVG, titled `title`; "" if nothing was recorded.
  virtual std::string picture(const std::string& /*title*/) const { return {}; }
  /// True if the episode that just ended is one to show (the kick: the ball was touched), and
  /// what makes it so, for the picture's title ("with a touch").
  virtual bool notable() const { return false; }
  virtual const char* notable_name() const { return "notable"; }
  /// Galleries (evaluate --gallery): the last recorded episode as a thumbnail, every episode in
  /// the same frame and scale so that episodes and models compare at a glance; "" if none.
  virtual std::string thumbnail(const std::string& /*title*/) const { return {}; }
  /// Where the episode that just ended started, in the pictures' frame, and how it went.
  struct StartMark {
    double x = 0, y = 0;
    int outcome = 0;  ///< 0 failed, 1 notable, 2 succeeded
  };
  virtual StartMark start_mark() const { return {}; }
  /// A map of where episodes started and how they went, as SVG; "" if the environment draws none.
  virtual std::string start_map(const std::vector<StartMark>& /*marks*/, const std::string& /*title*/) const {
    return {};
  }

  /// Oracles, for environments that have a controller which knows their world (the kick:
  /// kick_oracle.h): candidate `index` of its search, deciding within `ranges` (SI, outputs()
  /// order), reading this environment, which must outlive it; nullptr past the last candidate
  /// or if there is none. evaluate's oracle tries every candidate from every start.
  virtual std::unique_ptr<Chooser> oracle(int index, const std::vector<CommandRange>& ranges) const;
  /// The metric that is 1 for an episode that succeeded (the kick: "goal"), "" if none: the
  /// oracle's search prefers success, then the lowest sum of the score metrics.
  virtual std::string success_metric() const { return {}; }
};

/// Builds an environment; `decision_period` 0 means the environment's own decision timing.
/// @throws ScriptError for a timing the environment cannot do.
using EnvironmentFactory = std::function<std::unique_ptr<Environment>(double decision_period)>;

/// Registers `factory` under `name` (at static initialisation: `const bool registered =
/// register_environment(...)` in the environment's source). Returns true.
/// @throws fsrl::UsageError if the name is taken.
bool register_environment(const std::string& name, EnvironmentFactory factory);

/// The registered names, sorted.
std::vector<std::string> environment_names();

/// The environment registered as `name`.
/// @throws ScriptError for an unknown name (listing the known ones) or a timing it cannot do.
std::unique_ptr<Environment> make_environment(const std::string& name, double decision_period);

}  // namespace fsrl::trainer
