#include "fsrl/trainer/sarsa.h"

#include <algorithm>
#include <cmath>

#include "fsrl/error.h"

namespace fsrl::trainer {

double exploration_rate(const LearningParams& p, std::int64_t episode, std::int64_t episodes) {
  const auto e = static_cast<double>(episode);
  if (p.exploration == LearningParams::Exploration::kGeometric) {
    return p.epsilon * std::pow(p.epsilon_factor, e);
  }
  return p.epsilon * std::exp(-p.decay * e / static_cast<double>(episodes));
}

Learner::Learner(const LearningProblem& spec, std::shared_ptr<const BasisPlugin> plugin)
    : basis_(spec.basis), state_(spec.state), map_(spec.state, spec.basis, plugin),
      outputs_(spec.actions.size()), params_(spec.learning) {
  if (params_.trace_features == LearningParams::TraceFeatures::kUnnormalised) {
    if (params_.traces == LearningParams::Traces::kTrueOnline) {
      throw Error("unnormalised trace features do not go with true online traces (their dutch "
                  "traces assume the features Q sees)");
    }
    if (basis_.normalised) {
      BasisSpec raw = basis_;
      raw.normalised = false;
      unnormalised_map_ = std::make_unique<FeatureMap>(spec.state, raw, std::move(plugin));
    }
  }
  if (spec.centralized) {
    Agent a;
    a.layout.name = "joint";
    for (std::size_t p = 0; p < spec.actions.size(); ++p) {
      a.layout.outputs.push_back(spec.actions[p].name);
      a.layout.output_units.push_back(spec.actions[p].unit);
      a.output_index.push_back(p);
      a.to_si.push_back(spec.actions[p].to_si);
    }
    if (!spec.joint_actions.empty()) {
      for (const auto& row : spec.joint_actions) {
        a.layout.action_values.insert(a.layout.action_values.end(), row.begin(), row.end());
      }
    } else {  // the product, the first dimension varying slowest
      std::vector<std::size_t> digit(spec.actions.size(), 0);
      for (bool more = true; more;) {
        for (std::size_t p = 0; p < digit.size(); ++p) {
          a.layout.action_values.push_back(spec.actions[p].values[digit[p]]);
        }
        more = false;
        for (std::size_t p = digit.size(); p-- > 0;) {
          if (++digit[p] < spec.actions[p].values.size()) {
            more = true;
            break;
          }
          digit[p] = 0;
        }
      }
    }
    agents_.push_back(std::move(a));
  } else {
    for (std::size_t p = 0; p < spec.actions.size(); ++p) {
      Agent a;
      a.layout.name = spec.actions[p].name;
      a.layout.outputs = {spec.actions[p].name};
      a.layout.output_units = {spec.actions[p].unit};
      a.layout.action_values = spec.actions[p].values;
      a.output_index = {p};
      a.to_si = {spec.actions[p].to_si};
      agents_.push_back(std::move(a));
    }
  }
  std::size_t offset = 0;
  const std::size_t features = map_.num_features();
  for (Agent& a : agents_) {
    a.offset = offset;
    a.count = a.layout.num_actions();
    offset += a.count;
    a.slot.assign(features * a.count, -1);
  }
  row_stride_ = (offset + kRowAlign - 1) / kRowAlign * kRowAlign;
  weights_.assign(features * row_stride_, 0.0f);
  q_scratch_.assign(row_stride_, 0.0f);
}

Learner::Step Learner::make_step() const {
  Step s;
  s.features = map_.make_buffers();
  if (unnormalised_map_) s.unnormalised = unnormalised_map_->make_buffers();
  s.q.assign(row_stride_, 0.0f);
  s.actions.assign(agents_.size(), 0);
  return s;
}

void Learner::evaluate(std::span<const double> state, Step& step) const {
  const DecideStatus status = map_.compute(state, step.features);
  if (status != DecideStatus::kOk) {
    throw Error(std::string("the runtime refuses the state: ") + to_string(status));
  }
  accumulate_q(step.features, weights_.data(), row_stride_, step.q.data());
  // The same windows in the same order: only the values differ.
  if (unnormalised_map_) unnormalised_map_->compute(state, step.unnormalised);
}

void Learner::choose(Step& step, double epsilon, Rng& rng) const {
  for (std::size_t k = 0; k < agents_.size(); ++k) {
    const Agent& a = agents_[k];
    const float* q = step.q.data() + a.offset;
    if (rng.uniform() < epsilon) {
      step.actions[k] = static_cast<std::int32_t>(rng.below(a.count));
      continue;
    }
    std::size_t best = greedy_action(q, a.count);
    if (params_.random_greedy_ties) {
      std::size_t ties = 0;
      for (std::size_t i = best; i < a.count; ++i) ties += q[i] == q[best] ? 1 : 0;
      if (ties > 1) {
        for (std::size_t pick = rng.below(ties), i = best;; ++i) {
          if (q[i] == q[best] && pick-- == 0) {
            best = i;
            break;
          }
        }
      }
    }
    step.actions[k] = static_cast<std::int32_t>(best);
  }
}

void Learner::greedy(Step& step) const {
  for (std::size_t k = 0; k < agents_.size(); ++k) {
    const Agent& a = agents_[k];
    step.actions[k] = static_cast<std::int32_t>(greedy_action(step.q.data() + a.offset, a.count));
  }
}

void Learner::command(const Step& step, std::span<double> out) const {
  for (std::size_t k = 0; k < agents_.size(); ++k) {
    const Agent& a = agents_[k];
    const std::size_t p_count = a.layout.num_outputs();
    const auto action = static_cast<std::size_t>(step.actions[k]);
    for (std::size_t p = 0; p < p_count; ++p) {
      out[a.output_index[p]] = a.layout.action_values[action * p_count + p] * a.to_si[p];
    }
  }
}

void Learner::begin_episode() {
  for (Agent& a : agents_) {
    for (const auto& t : a.traces) a.slot[t.key] = -1;
    a.traces.clear();
    a.q_old = 0;
  }
}

void Learner::update(const Step& s, std::span<const double> rewards, const Step* next) {
  if (rewards.size() != agents_.size()) {
    throw Error("the update got " + std::to_string(rewards.size()) + " rewards for " +
                std::to_string(agents_.size()) + " agents");
  }
  accumulate_q(s.features, weights_.data(), row_stride_, q_scratch_.data());  // current weights
  // What the traces add: the features as Q sees them, or before normalising.
  const float* trace_phi = unnormalised_map_ ? s.unnormalised.value.data() : s.features.value.data();
  const auto decay = static_cast<float>(params_.gamma * params_.lambda);
  const auto cutoff = static_cast<float>(params_.trace_cutoff);
  const bool true_online = params_.traces == LearningParams::Traces::kTrueOnline;
  for (std::size_t k = 0; k < agents_.size(); ++k) {
    Agent& a = agents_[k];
    const auto action = static_cast<std::size_t>(s.actions[k]);
    const double q = static_cast<double>(q_scratch_[a.offset + action]);
    const double q_next =
        next ? static_cast<double>(next->q[a.offset + static_cast<std::size_t>(next->actions[k])]) : 0.0;
    double delta = rewards[k] - q;
    if (next) delta += params_.gamma * q_next;
    if (!std::isfinite(delta)) {
      throw Error("learning diverged: the TD error of agent '" + a.layout.name +
                               "' is not finite (learning rate too large?)");
    }
    // True online: e.x with the traces before their decay.
    double e_dot_x = 0;
    if (true_online) {
      for (std::size_t j = 0; j < s.features.count; ++j) {
        const float phi = s.features.value[j];
        if (phi <= 0.0f) continue;
        const std::int32_t slot = a.slot[static_cast<std::uint32_t>(s.features.index[j] * a.count + action)];
        if (slot >= 0) e_dot_x += static_cast<double>(a.traces[static_cast<std::size_t>(slot)].value * phi);
      }
    }
    const auto dutch = static_cast<float>(1.0 - params_.alpha * params_.gamma * params_.lambda * e_dot_x);
    // Decay, dropping what falls below the cut-off.
    for (std::size_t i = 0; i < a.traces.size();) {
      a.traces[i].value *= decay;
      if (a.traces[i].value < cutoff) {
        a.slot[a.traces[i].key] = -1;
        a.traces[i] = a.traces.back();
        a.traces.pop_back();
        if (i < a.traces.size()) a.slot[a.traces[i].key] = static_cast<std::int32_t>(i);
      } else {
        ++i;
      }
    }
    // The active features of (s, a).
    for (std::size_t j = 0; j < s.features.count; ++j) {
      const float phi = trace_phi[j];
      if (phi <= 0.0f) continue;
      const auto key = static_cast<std::uint32_t>(s.features.index[j] * a.count + action);
      std::int32_t& slot = a.slot[key];
      const float add = true_online ? dutch * phi : phi;
      if (slot < 0) {
        slot = static_cast<std::int32_t>(a.traces.size());
        const auto weight = static_cast<std::uint32_t>(
            static_cast<std::size_t>(s.features.index[j]) * row_stride_ + a.offset + action);
        a.traces.push_back({key, weight, add});
      } else {
        float& e = a.traces[static_cast<std::size_t>(slot)].value;
        e = params_.traces == LearningParams::Traces::kReplacing ? std::max(e, phi) : e + add;
      }
    }
    const auto step = static_cast<float>(params_.alpha * (true_online ? delta + q - a.q_old : delta));
    for (const auto& t : a.traces) weights_[t.weight] += step * t.value;
    if (true_online) {
      const auto correction = static_cast<float>(params_.alpha * (q - a.q_old));
      for (std::size_t j = 0; j < s.features.count; ++j) {
        const float phi = s.features.value[j];
        if (phi <= 0.0f) continue;
        weights_[s.features.index[j] * row_stride_ + a.offset + action] -= correction * phi;
      }
      a.q_old = q_next;
    }
  }
}

std::size_t Learner::trace_size() const {
  std::size_t n = 0;
  for (const Agent& a : agents_) n += a.traces.size();
  return n;
}

Model Learner::model() const {
  Model m;
  m.state = state_;
  m.basis = basis_;
  const std::size_t features = map_.num_features();
  for (const Agent& a : agents_) {
    fsrl::Agent out = a.layout;
    out.weights.resize(features * a.count);
    for (std::size_t f = 0; f < features; ++f) {
      std::copy_n(weights_.data() + f * row_stride_ + a.offset, a.count,
                  out.weights.data() + f * a.count);
    }
    m.agents.push_back(std::move(out));
  }
  return m;
}

}  // namespace fsrl::trainer
