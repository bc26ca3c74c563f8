#include "fsrl/learning/environment.h"

#include <algorithm>
#include <cstdio>
#include <map>
#include "fsrl/error.h"
#include "fsrl/text.h"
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

WorldSettings::WorldSettings(std::string environment, const EnvironmentOptions& options)
    : environment_(std::move(environment)), options_(options) {}

double WorldSettings::take(const std::string& name, double fallback, double lo, double hi) {
  known_.push_back(name);
  for (const auto& [key, value] : options_.world) {
    if (key != name) continue;
    if (!(value >= lo && value <= hi)) {
      char range[96];
      std::snprintf(range, sizeof range, " must be in [%g, %g], got %g", lo, hi, value);
      throw ScriptError("environment '" + environment_ + "': world." + name + range);
    }
    return value;
  }
  return fallback;
}

void WorldSettings::finish() const {
  for (const auto& entry : options_.world) {
    if (std::find(known_.begin(), known_.end(), entry.first) != known_.end()) continue;
    std::string known;
    for (const auto& k : known_) known += (known.empty() ? "" : ", ") + k;
    throw ScriptError("environment '" + environment_ + "' has no world setting '" +
                      fsrl::escape_text(entry.first, 48) + "' (it knows: " + (known.empty() ? "none" : known) + ")");
  }
}

std::unique_ptr<Environment> make_environment(const std::string& name, const EnvironmentOptions& options) {
  const auto it = registry().find(name);
  if (it == registry().end()) {
    std::string known;
    for (const auto& n : environment_names()) known += (known.empty() ? "" : ", ") + n;
    throw ScriptError("unknown environment '" + name + "' (known: " + known + ")");
  }
  return it->second(options);
}

}  // namespace fsrl::trainer
