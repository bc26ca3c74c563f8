#include "fsrl/trainer/scenario_env.h"

#include "fsrl/basis_plugin.h"
#include "fsrl/error.h"

namespace fsrl::trainer {

ScenarioEnv::ScenarioEnv(const std::string& scenario, std::uint64_t seed, const SandboxLimits& limits)
    : scenario_(Scenario::load(scenario, limits)),
      env_(make_environment(scenario_->spec().environment, scenario_->spec().decision_period)),
      start_rng_(derive_seed(seed, 0)) {
  scenario_->bind(*env_);
  learner_ = std::make_unique<Learner>(scenario_->spec(), BasisPlugin::find(scenario_->spec().basis.kernel));
  step_ = learner_->make_step();
  const Model shape = learner_->model();
  for (const Agent& a : shape.agents) {
    counts_.push_back(a.num_actions());
    names_.push_back(a.name);
  }
  state_.assign(scenario_->spec().state.size(), 0);
  rewards_.assign(learner_->num_agents(), 0);
  command_.assign(env_->outputs().size(), 0);
}

ScenarioEnv::~ScenarioEnv() = default;

std::span<const double> ScenarioEnv::reset(std::optional<std::uint64_t> seed) {
  if (seed) start_rng_ = Rng(derive_seed(*seed, 0));
  running_ = false;
  start_episode(*scenario_, *env_, start_rng_, state_);
  running_ = true;
  return state_;
}

ScenarioEnv::StepResult ScenarioEnv::step(std::span<const std::int64_t> actions) {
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
    step_.actions[k] = static_cast<std::int32_t>(actions[k]);
  }
  learner_->command(step_, command_);
  running_ = false;  // until the step has gone through: an error leaves the episode ended
  env_->step(command_);
  StepResult r;
  const Ending ending = end_of_step(*scenario_, *env_, rewards_, r.reward);
  scenario_->features(state_);
  r.terminated = ending == Ending::kTerminal;
  r.truncated = ending == Ending::kStepCap;
  running_ = ending == Ending::kNone;
  return r;
}

}  // namespace fsrl::trainer
