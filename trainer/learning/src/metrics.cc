#include "fsrl/learning/metrics.h"

#include <set>

#include "fsrl/error.h"

namespace fsrl::trainer {

JoinedMetrics::JoinedMetrics(const EpisodeMetrics& env, const EpisodeMetrics* task)
    : env_(env), task_(task), names_(env.metric_names()), env_count_(names_.size()) {
  if (!task_) return;
  std::set<std::string> seen(names_.begin(), names_.end());
  for (const std::string& name : task_->metric_names()) {
    if (!seen.insert(name).second) {
      throw Error("metric '" + name + "' is reported twice (by the environment and by the scenario)");
    }
    names_.push_back(name);
  }
}

void JoinedMetrics::metrics(std::span<double> out) const {
  env_.metrics(out.first(env_count_));
  if (task_) task_->metrics(out.subspan(env_count_));
}

std::vector<std::string> JoinedMetrics::score_metrics() const {
  auto own = task_ ? task_->score_metrics() : std::vector<std::string>{};
  return own.empty() ? env_.score_metrics() : own;
}

std::vector<std::string> JoinedMetrics::headline_metrics() const {
  auto own = task_ ? task_->headline_metrics() : std::vector<std::string>{};
  return own.empty() ? env_.headline_metrics() : own;
}

std::string JoinedMetrics::success_metric() const {
  std::string own = task_ ? task_->success_metric() : std::string();
  return own.empty() ? env_.success_metric() : own;
}

}  // namespace fsrl::trainer
