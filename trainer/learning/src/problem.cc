#include "fsrl/learning/problem.h"

#include <cmath>
#include <set>

#include "fsrl/error.h"

namespace fsrl::trainer {
namespace {

void in01(double v, const char* name, bool closed) {
  if (!(v > 0 && (closed ? v <= 1 : v < 1))) {
    throw Error(std::string("learning: ") + name + " must be in (0, 1" + (closed ? "]" : ")"));
  }
}

}  // namespace

void validate(const LearningParams& p) {
  if (p.traces == LearningParams::Traces::kTrueOnline &&
      p.trace_features == LearningParams::TraceFeatures::kUnnormalised) {
    throw Error("learning: trace_features = \"unnormalised\" does not go with "
                "traces = \"true_online\" (dutch traces assume the features Q sees)");
  }
  if (p.coordination == LearningParams::Coordination::kFrequencyAdjusted &&
      p.selection != LearningParams::Selection::kSoftmax) {
    throw Error("learning: coordination = \"frequency_adjusted\" scales each step by the softmax "
                "probabilities of the actions taken: give selection = \"softmax\"");
  }
  if (!(std::abs(p.initial_q) <= 1e9)) throw Error("learning: initial_q must be a finite number within +-1e9");
  in01(p.alpha, "alpha", true);
  in01(p.gamma, "gamma", true);
  in01(p.lambda, "lambda", true);
  in01(p.trace_cutoff, "trace_cutoff", false);
  if (!(p.decay >= 0)) throw Error("learning: decay must be >= 0");
  if (!(p.epsilon >= 0 && p.epsilon <= 1)) throw Error("learning: epsilon must be in [0, 1]");
  if (p.exploration == LearningParams::Exploration::kGeometric) in01(p.epsilon_factor, "epsilon_factor", true);
  if (p.selection == LearningParams::Selection::kSoftmax) {
    if (!(p.temperature >= 0 && std::isfinite(p.temperature))) {
      throw Error("learning: temperature must be a finite number >= 0");
    }
    if (!(p.temperature_floor > 0 && std::isfinite(p.temperature_floor))) {
      throw Error("learning: temperature_floor must be a finite number > 0");
    }
  }
  if (p.episodes < 1) throw Error("learning: episodes must be an integer >= 1");
}

void validate(const LearningProblem& problem) {
  validate(problem.learning);
  if (!(problem.basis.sigma > 0) || !(problem.basis.width > 0)) {
    throw Error("basis: sigma and width must be > 0");
  }
  if (problem.actions.empty()) throw Error("agents: no action dimension");
  std::set<std::string> names;
  std::uint64_t product = 1;
  for (const ActionDim& a : problem.actions) {
    if (!names.insert(a.name).second) throw Error("agents: '" + a.name + "' is declared twice");
    if (a.values.empty()) throw Error("agent '" + a.name + "': no action values");
    if (a.values.size() > kMaxActions) {
      throw Error("agent '" + a.name + "': " + std::to_string(a.values.size()) +
                  " actions, more than the limit of " + std::to_string(kMaxActions));
    }
    for (double v : a.values) {
      if (!std::isfinite(v)) throw Error("agent '" + a.name + "': an action value is not finite");
    }
    if (problem.centralized && !a.observes.empty()) {
      throw Error("agent '" + a.name + "': observes is for decentralized agents (the joint agent sees the whole state)");
    }
    product = std::min<std::uint64_t>(product * a.values.size(), kMaxJointActions + 1);
  }
  if (!problem.centralized) {
    if (!problem.joint_actions.empty()) throw Error("agents: joint needs decomposition = \"centralized\"");
    return;
  }
  if (problem.joint_actions.empty() && product > kMaxJointActions) {
    throw Error("agents: the product of the agents' values has more than the limit of " +
                std::to_string(kMaxJointActions) + " joint actions");
  }
  if (problem.joint_actions.size() > kMaxJointActions) {
    throw Error("agents: joint lists " + std::to_string(problem.joint_actions.size()) +
                " rows, more than the limit of " + std::to_string(kMaxJointActions));
  }
  for (std::size_t i = 0; i < problem.joint_actions.size(); ++i) {
    const auto& row = problem.joint_actions[i];
    if (row.size() != problem.actions.size()) {
      throw Error("agents: joint[" + std::to_string(i + 1) + "] must list one value per agent (" +
                  std::to_string(problem.actions.size()) + ")");
    }
    for (double v : row) {
      if (!std::isfinite(v)) throw Error("agents: joint[" + std::to_string(i + 1) + "] holds a value that is not finite");
    }
  }
}

void AgentActions::command(std::size_t action, std::span<double> command) const {
  const std::size_t p_count = layout.num_outputs();
  for (std::size_t p = 0; p < p_count; ++p) {
    command[output_index[p]] = layout.action_values[action * p_count + p] * to_si[p];
  }
}

std::vector<AgentActions> agent_actions(const LearningProblem& problem) {
  std::vector<AgentActions> agents;
  if (!problem.centralized) {
    for (std::size_t p = 0; p < problem.actions.size(); ++p) {
      const ActionDim& d = problem.actions[p];
      AgentActions a;
      a.layout.name = d.name;
      a.layout.outputs = {d.name};
      a.layout.output_units = {d.unit};
      a.layout.action_values = d.values;
      a.output_index = {p};
      a.to_si = {d.to_si};
      agents.push_back(std::move(a));
    }
    return agents;
  }
  AgentActions a;
  a.layout.name = "joint";
  for (std::size_t p = 0; p < problem.actions.size(); ++p) {
    a.layout.outputs.push_back(problem.actions[p].name);
    a.layout.output_units.push_back(problem.actions[p].unit);
    a.output_index.push_back(p);
    a.to_si.push_back(problem.actions[p].to_si);
  }
  if (!problem.joint_actions.empty()) {
    for (const auto& row : problem.joint_actions) {
      a.layout.action_values.insert(a.layout.action_values.end(), row.begin(), row.end());
    }
  } else {  // the product, the first dimension varying slowest
    std::vector<std::size_t> digit(problem.actions.size(), 0);
    for (bool more = true; more;) {
      for (std::size_t p = 0; p < digit.size(); ++p) {
        a.layout.action_values.push_back(problem.actions[p].values[digit[p]]);
      }
      more = false;
      for (std::size_t p = digit.size(); p-- > 0;) {
        if (++digit[p] < problem.actions[p].values.size()) {
          more = true;
          break;
        }
        digit[p] = 0;
      }
    }
  }
  agents.push_back(std::move(a));
  return agents;
}

}  // namespace fsrl::trainer
