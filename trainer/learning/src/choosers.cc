#include "fsrl/learning/choosers.h"

#include <chrono>
#include <cmath>

#include "fsrl/error.h"

namespace fsrl::trainer {

void SarsaChooser::begin(std::span<const double> state, std::span<double> command) {
  learner_.begin_episode();
  learner_.evaluate(state, cur_);
  choose(cur_);
  learner_.command(cur_, command);
}

void SarsaChooser::choose(Learner::Step& step) {
  if (learner_.params().selection == LearningParams::Selection::kSoftmax) {
    learner_.choose_softmax(step, exploration_, explore_);
  } else {
    learner_.choose(step, exploration_, explore_);
  }
}

bool SarsaChooser::wants_state(Ending ending) const {
  const LearningParams& p = learner_.params();
  return (ending == Ending::kTerminal && p.bootstrap_at_terminal) ||
         (ending == Ending::kStepCap && p.bootstrap_at_cap);
}

void SarsaChooser::next(std::span<const double> rewards, std::span<const double> state, Ending ending,
                        std::span<double> command) {
  if (ending != Ending::kNone && !wants_state(ending)) {
    learner_.update(cur_, rewards, nullptr);
    return;
  }
  learner_.evaluate(state, next_);
  choose(next_);
  learner_.update(cur_, rewards, &next_);
  if (ending != Ending::kNone) return;
  std::swap(cur_, next_);
  learner_.command(cur_, command);
}

PolicyChooser::PolicyChooser(std::shared_ptr<const Policy> policy, const Environment& env)
    : policy_(std::move(policy)), ws_(*policy_) {
  const auto& outputs = env.outputs();
  std::vector<bool> set(outputs.size(), false);
  for (std::size_t k = 0; k < policy_->num_agents(); ++k) {
    const Agent& a = policy_->model().agents[k];
    for (std::size_t p = 0; p < a.num_outputs(); ++p) {
      std::size_t c = outputs.size();
      for (std::size_t i = 0; i < outputs.size(); ++i) c = outputs[i].name == a.outputs[p] ? i : c;
      if (c == outputs.size()) throw Error("model output '" + a.outputs[p] + "' is not a command of the environment");
      double factor = NAN;
      for (const auto& [unit, f] : outputs[c].units) factor = unit == a.output_units[p] ? f : factor;
      if (std::isnan(factor)) throw Error("model output '" + a.outputs[p] + "': unit '" + a.output_units[p] + "' unknown to the environment");
      outputs_.push_back({k, p, c, factor});
      set[c] = true;
    }
  }
  for (std::size_t i = 0; i < outputs.size(); ++i) {
    if (!set[i]) throw Error("the model sets no '" + outputs[i].name + "' command");
  }
}

void PolicyChooser::decide_into(std::span<const double> state, std::span<double> command) {
  const auto t0 = std::chrono::steady_clock::now();
  const DecideStatus status = decide(*policy_, state, ws_);
  latency_.push_back(std::chrono::duration<double, std::nano>(std::chrono::steady_clock::now() - t0).count());
  if (status != DecideStatus::kOk) throw Error(std::string("decide refused the state: ") + to_string(status));
  for (const auto& m : outputs_) {
    command[m.command] =
        policy_->action_value(m.agent, static_cast<std::size_t>(ws_.actions()[m.agent]), m.output) * m.to_si;
  }
}

void PolicyChooser::begin(std::span<const double> state, std::span<double> command) {
  decide_into(state, command);
}

void PolicyChooser::next(std::span<const double>, std::span<const double> state, Ending ending,
                         std::span<double> command) {
  if (ending == Ending::kNone) decide_into(state, command);
}

void RandomChooser::begin(std::span<const double>, std::span<double> command) {
  for (std::size_t i = 0; i < actions_.size(); ++i) {
    const auto& a = actions_[i];
    command[i] = a.values[rng_.below(a.values.size())] * a.to_si;
  }
}

void RandomChooser::next(std::span<const double>, std::span<const double> state, Ending ending,
                         std::span<double> command) {
  if (ending == Ending::kNone) begin(state, command);
}

}  // namespace fsrl::trainer
