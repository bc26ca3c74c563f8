#include "fsrl/learning/environment.h"

#include <map>
#include "fsrl/error.h"
#include "fsrl/learning/metrics.h"

namespace fsrl::trainer {
namespace {

std::map<std::string, EnvironmentFactory>& registry() {
  static std::map<std::string, EnvironmentFactory> r;
  return r;
}

}  // namespace

const EpisodeMetrics& metrics_of(const Environment& env) {
  struct None final : EpisodeMetrics {
    std::vector<std::string> metric_names() const override { return {}; }
    void metrics(std::span<double>) const override {}
  };
  static const None none;
  const EpisodeMetrics* m = env.episode_metrics();
  return m ? *m : none;
}

bool register_environment(const std::string& name, EnvironmentFactory factory) {
  if (!registry().emplace(name, std::move(factory)).second) {
    throw UsageError("environment '" + name + "' is registered twice");
  }
  return true;
}

std::vector<std::string> environment_names() {
  std::vector<std::string> names;
  for (const auto& entry : registry()) names.push_back(entry.first);
  return names;
}

std::unique_ptr<Environment> make_environment(const std::string& name, double decision_period) {
  const auto it = registry().find(name);
  if (it == registry().end()) {
    std::string known;
    for (const auto& n : environment_names()) known += (known.empty() ? "" : ", ") + n;
    throw ScriptError("unknown environment '" + name + "' (known: " + known + ")");
  }
  return it->second(decision_period);
}

}  // namespace fsrl::trainer
