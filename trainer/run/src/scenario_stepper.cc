#include "fsrl/run/scenario_stepper.h"

#include "fsrl/basis_plugin.h"
#include "fsrl/error.h"
#include "fsrl/feature_map.h"

namespace fsrl::trainer {

ScenarioStepper::ScenarioStepper(const std::string& scenario, std::uint64_t seed, const SandboxLimits& limits)
    : scenario_(Scenario::load(scenario, limits)),
      env_(make_environment(scenario_->spec().environment, scenario_->spec().environment_options())),
      start_rng_(derive_seed(seed, 0)) {
  scenario_->bind(*env_);
  metrics_ = std::make_unique<JoinedMetrics>(metrics_of(*env_), scenario_->episode_metrics());
  // The basis plugin is loaded and checked against the state as training would, though no
  // features are computed here: a scenario that cannot train fails now, not at its first step.
  FeatureMap(scenario_->spec().state, scenario_->spec().basis, BasisPlugin::find(scenario_->spec().basis.kernel));
  agents_ = agent_actions(scenario_->spec());
  for (const AgentActions& a : agents_) {
    counts_.push_back(a.layout.num_actions());
    names_.push_back(a.layout.name);
  }
  state_.assign(scenario_->spec().state.size(), 0);
  rewards_.assign(agents_.size(), 0);
  command_.assign(env_->outputs().size(), 0);
}

ScenarioStepper::~ScenarioStepper() = default;

std::span<const double> ScenarioStepper::reset(std::optional<std::uint64_t> seed) {
  if (seed) start_rng_ = Rng(derive_seed(*seed, 0));
  running_ = false;
  start_episode(*scenario_, *env_, start_rng_, state_);
  running_ = true;
  return state_;
}

ScenarioStepper::StepResult ScenarioStepper::step(std::span<const std::int64_t> actions) {
  if (!running_) throw UsageError("step: the episode has ended or not started: call reset()");
  if (actions.size() != counts_.size()) {
    throw Error("step: " + std::to_string(actions.size()) + " actions for " + std::to_string(counts_.size()) +
                " agents");
  }
  for (std::size_t k = 0; k < counts_.size(); ++k) {
    if (actions[k] < 0 || static_cast<std::uint64_t>(actions[k]) >= counts_[k]) {
      throw Error("step: action " + std::to_string(actions[k]) + " of agent '" + names_[k] + "' is not in [0, " +
                  std::to_string(counts_[k]) + ")");
    }
  }
  for (std::size_t k = 0; k < agents_.size(); ++k) agents_[k].command(static_cast<std::size_t>(actions[k]), command_);
  running_ = false;  // until the step has gone through: an error leaves the episode ended
  scenario_->actuate(command_);
  env_->step(command_);
  StepResult r;
  const Ending ending = end_of_step(*scenario_, *env_, rewards_, r.reward);
  scenario_->state(state_);
  if (recording_ && scenario_->has_highlight()) drawing().highlight(scenario_->highlight());
  r.terminated = ending == Ending::kTerminal;
  r.truncated = ending == Ending::kStepCap;
  running_ = ending == Ending::kNone;
  return r;
}

EpisodeDrawing& ScenarioStepper::drawing() {
  EpisodeDrawing* d = env_->drawing();
  if (!d) throw UsageError("environment '" + scenario_->spec().environment + "' draws no pictures");
  return *d;
}

void ScenarioStepper::set_recording(bool on) {
  drawing().set_recording(on);
  recording_ = on;
}

std::string ScenarioStepper::picture(const std::string& title) { return drawing().picture(title); }

}  // namespace fsrl::trainer
