#include "fsrl/learning/sarsa.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "fsrl/error.h"

namespace fsrl::trainer {

double schedule_factor(const LearningParams& p, std::int64_t episode, std::int64_t episodes) {
  const auto e = static_cast<double>(episode);
  if (p.exploration == LearningParams::Exploration::kGeometric) return std::pow(p.epsilon_factor, e);
  return std::exp(-p.decay * e / static_cast<double>(episodes));
}

double exploration_rate(const LearningParams& p, std::int64_t episode, std::int64_t episodes) {
  return p.epsilon * schedule_factor(p, episode, episodes);
}

double softmax_temperature(const LearningParams& p, std::int64_t episode, std::int64_t episodes) {
  return p.temperature_floor + p.temperature * schedule_factor(p, episode, episodes);
}

Learner::Learner(const LearningProblem& spec, std::shared_ptr<const BasisPlugin> plugin)
    : basis_(spec.basis), state_(spec.state), outputs_(spec.actions.size()), params_(spec.learning) {
  validate(spec);
  for (AgentActions& x : agent_actions(spec)) {
    Agent a;
    a.actions = std::move(x);
    agents_.push_back(std::move(a));
  }
  add_views(spec, plugin);
}

// The dimensions each agent observes, by name in the state's order (all when none are named),
// and one view per distinct set, in the order of the agents that first use it.
void Learner::add_views(const LearningProblem& spec, const std::shared_ptr<const BasisPlugin>& plugin) {
  for (std::size_t k = 0; k < agents_.size(); ++k) {
    Agent& a = agents_[k];
    const std::vector<std::string> none;
    const std::vector<std::string>& names = spec.centralized ? none : spec.actions[k].observes;
    std::vector<std::size_t> dims;
    for (const std::string& name : names) {
      std::size_t i = 0;
      while (i < state_.size() && state_[i].name != name) ++i;
      if (i == state_.size()) {
        throw Error("agent '" + a.actions.layout.name + "' observes '" + name + "', which is not a state dimension");
      }
      if (!dims.empty() && i <= dims.back()) {
        throw Error("agent '" + a.actions.layout.name + "' observes '" + name +
                    "' out of the state's order or twice (list the dimensions as the state declares them)");
      }
      dims.push_back(i);
    }
    if (dims.empty() || dims.size() == state_.size()) {
      dims.resize(state_.size());
      for (std::size_t i = 0; i < dims.size(); ++i) dims[i] = i;
    }
    std::size_t v = 0;
    while (v < views_.size() && views_[v].dims != dims) ++v;
    if (v == views_.size()) {
      std::vector<StateDim> seen;
      for (std::size_t i : dims) seen.push_back(state_[i]);
      View view{dims, dims.size() == state_.size(), FeatureMap(seen, basis_, plugin), nullptr, 0, 0};
      if (params_.trace_features == LearningParams::TraceFeatures::kUnnormalised && basis_.normalised) {
        BasisSpec raw = basis_;
        raw.normalised = false;
        view.unnormalised_map = std::make_unique<FeatureMap>(seen, raw, plugin);
      }
      views_.push_back(std::move(view));
    }
    View& view = views_[v];
    a.view = v;
    a.offset = view.row_stride;  // the view's actions so far
    a.count = a.actions.layout.num_actions();
    view.row_stride += a.count;
  }
  std::uint64_t weights = 0;  // 64 bits: counted before anything is allocated from it
  for (View& view : views_) {
    view.row_stride = (view.row_stride + kRowAlign - 1) / kRowAlign * kRowAlign;
    view.weight_base = static_cast<std::size_t>(weights);
    weights += static_cast<std::uint64_t>(view.map.num_features()) * view.row_stride;
  }
  if (weights > kMaxFusedWeights) {
    throw Error("the agents' views would take " + std::to_string(weights) +
                " weights with each view's rows padded to " + std::to_string(kRowAlign) +
                ", more than the limit of " + std::to_string(kMaxFusedWeights) +
                " (agents that observe the same dimensions share a view)");
  }
  for (Agent& a : agents_) a.slot.assign(views_[a.view].map.num_features() * a.count, -1);
  for (const View& view : views_) q_scratch_.emplace_back(view.row_stride, 0.0f);
  weights_.assign(static_cast<std::size_t>(weights), 0.0f);  // padding columns stay 0
  for (const Agent& a : agents_) {
    const View& view = views_[a.view];
    for (std::size_t f = 0; f < view.map.num_features(); ++f) {
      std::fill_n(weights_.data() + view.weight_base + f * view.row_stride + a.offset, a.count,
                  static_cast<float>(params_.initial_q));
    }
  }
}

Learner::Step Learner::make_step() const {
  Step s;
  for (const View& view : views_) {
    Step::View b;
    b.features = view.map.make_buffers();
    if (view.unnormalised_map) b.unnormalised = view.unnormalised_map->make_buffers();
    b.q.assign(view.row_stride, 0.0f);
    if (!view.all_dims) b.state.assign(view.dims.size(), 0.0);
    s.views.push_back(std::move(b));
  }
  s.actions.assign(agents_.size(), 0);
  s.probabilities.assign(agents_.size(), 1.0);
  return s;
}

namespace {

void refuse(DecideStatus status) {
  if (status != DecideStatus::kOk) {
    throw Error(std::string("the runtime refuses the state: ") + to_string(status));
  }
}

}  // namespace

void Learner::evaluate(std::span<const double> state, Step& step) const {
  if (!views_[0].all_dims) {  // what decide() checks of a state whose dimensions are split
    if (state.size() != state_.size()) refuse(DecideStatus::kWrongStateSize);
    for (std::size_t i = 0; i < state_.size(); ++i) refuse(check_state_value(state_[i], state[i]));
  }
  for (std::size_t v = 0; v < views_.size(); ++v) {
    const View& view = views_[v];
    Step::View& b = step.views[v];
    std::span<const double> seen = state;
    if (!view.all_dims) {
      for (std::size_t j = 0; j < view.dims.size(); ++j) b.state[j] = state[view.dims[j]];
      seen = b.state;
    }
    refuse(view.map.compute_q(seen, b.features, weights_.data() + view.weight_base, view.row_stride, b.q.data()));
    // The same windows in the same order: only the values differ.
    if (view.unnormalised_map) view.unnormalised_map->compute(seen, b.unnormalised);
  }
}

void Learner::choose(Step& step, double epsilon, Rng& rng) const {
  for (std::size_t k = 0; k < agents_.size(); ++k) {
    const Agent& a = agents_[k];
    const float* q = step.views[a.view].q.data() + a.offset;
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

void Learner::choose_softmax(Step& step, double temperature, Rng& rng) const {
  for (std::size_t k = 0; k < agents_.size(); ++k) {
    const Agent& a = agents_[k];
    const float* q = step.views[a.view].q.data() + a.offset;
    const double best = q[greedy_action(q, a.count)];
    // The cumulative weights, each exponential once (grown to the largest agent once).
    if (softmax_scratch_.size() < a.count) softmax_scratch_.resize(a.count);
    double sum = 0;
    for (std::size_t i = 0; i < a.count; ++i) softmax_scratch_[i] = sum += std::exp((q[i] - best) / temperature);
    const double u = rng.uniform() * sum;  // sum >= 1: the best action's term is 1
    std::size_t pick = a.count - 1;
    for (std::size_t i = 0; i < a.count; ++i) {
      if (u <= softmax_scratch_[i]) {
        pick = i;
        break;
      }
    }
    step.actions[k] = static_cast<std::int32_t>(pick);
    step.probabilities[k] = (softmax_scratch_[pick] - (pick > 0 ? softmax_scratch_[pick - 1] : 0.0)) / sum;
  }
}

void Learner::greedy(Step& step) const {
  for (std::size_t k = 0; k < agents_.size(); ++k) {
    const Agent& a = agents_[k];
    step.actions[k] = static_cast<std::int32_t>(greedy_action(step.views[a.view].q.data() + a.offset, a.count));
  }
}

void Learner::command(const Step& step, std::span<double> out) const {
  for (std::size_t k = 0; k < agents_.size(); ++k) {
    agents_[k].actions.command(static_cast<std::size_t>(step.actions[k]), out);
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
  for (std::size_t v = 0; v < views_.size(); ++v) {  // Q with the current weights
    accumulate_q(s.views[v].features, weights_.data() + views_[v].weight_base, views_[v].row_stride,
                 q_scratch_[v].data());
  }
  const auto decay = static_cast<float>(params_.gamma * params_.lambda);
  const auto cutoff = static_cast<float>(params_.trace_cutoff);
  const bool true_online = params_.traces == LearningParams::Traces::kTrueOnline;
  // Frequency-adjusted coordination (Episode.m's MAapproach 1): 1 - the least sure agent's
  // probability, so the step is small only where every agent was sure of its action.
  double alpha = params_.alpha;
  if (params_.coordination == LearningParams::Coordination::kFrequencyAdjusted) {
    const double least_sure = *std::min_element(s.probabilities.begin(), s.probabilities.end());
    alpha *= std::clamp(1.0 - least_sure, 1e-3, 1.0);
  }
  for (std::size_t k = 0; k < agents_.size(); ++k) {
    Agent& a = agents_[k];
    const View& view = views_[a.view];
    const SparseFeatures& features = s.views[a.view].features;
    // What the traces add: the features as Q sees them, or before normalising.
    const float* trace_phi =
        view.unnormalised_map ? s.views[a.view].unnormalised.value.data() : features.value.data();
    const auto action = static_cast<std::size_t>(s.actions[k]);
    const double q = static_cast<double>(q_scratch_[a.view][a.offset + action]);
    const double q_next =
        next ? static_cast<double>(next->views[a.view].q[a.offset + static_cast<std::size_t>(next->actions[k])])
             : 0.0;
    double delta = rewards[k] - q;
    if (next) delta += params_.gamma * q_next;
    if (!std::isfinite(delta)) {
      throw LearningDiverged("learning diverged: the TD error of agent '" + a.actions.layout.name +
                             "' is not finite (learning rate too large?)");
    }
    // True online: e.x with the traces before their decay.
    double e_dot_x = 0;
    if (true_online) {
      for (std::size_t j = 0; j < features.count; ++j) {
        const float phi = features.value[j];
        if (phi <= 0.0f) continue;
        const std::int32_t slot = a.slot[static_cast<std::uint32_t>(features.index[j] * a.count + action)];
        if (slot >= 0) e_dot_x += static_cast<double>(a.traces[static_cast<std::size_t>(slot)].value * phi);
      }
    }
    const auto dutch = static_cast<float>(1.0 - alpha * params_.gamma * params_.lambda * e_dot_x);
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
    for (std::size_t j = 0; j < features.count; ++j) {
      const float phi = trace_phi[j];
      if (phi <= 0.0f) continue;
      const auto key = static_cast<std::uint32_t>(features.index[j] * a.count + action);
      std::int32_t& slot = a.slot[key];
      const float add = true_online ? dutch * phi : phi;
      if (slot < 0) {
        slot = static_cast<std::int32_t>(a.traces.size());
        const auto weight = static_cast<std::uint32_t>(
            view.weight_base + static_cast<std::size_t>(features.index[j]) * view.row_stride + a.offset + action);
        a.traces.push_back({key, weight, add});
      } else {
        float& e = a.traces[static_cast<std::size_t>(slot)].value;
        e = params_.traces == LearningParams::Traces::kReplacing ? std::max(e, phi) : e + add;
      }
    }
    const auto step = static_cast<float>(alpha * (true_online ? delta + q - a.q_old : delta));
    for (const auto& t : a.traces) {
      float& w = weights_[t.weight];
      w += step * t.value;
      // Finite but beyond what a model file holds (model.h: kMaxMagnitude): diverging too.
      if (!(std::abs(w) <= kMaxMagnitude)) {
        char value[32];
        std::snprintf(value, sizeof value, "%.3g", static_cast<double>(w));
        throw LearningDiverged("learning diverged: a weight of agent '" + a.actions.layout.name + "' reached " +
                               value + ", beyond the model file's limit of 1e15 (learning rate too large?)");
      }
    }
    if (true_online) {
      const auto correction = static_cast<float>(alpha * (q - a.q_old));
      for (std::size_t j = 0; j < features.count; ++j) {
        const float phi = features.value[j];
        if (phi <= 0.0f) continue;
        weights_[view.weight_base + features.index[j] * view.row_stride + a.offset + action] -= correction * phi;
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
  for (const Agent& a : agents_) {
    const View& view = views_[a.view];
    const std::size_t features = view.map.num_features();
    fsrl::Agent out = a.actions.layout;
    if (!view.all_dims) out.observes = view.dims;
    out.weights.resize(features * a.count);
    for (std::size_t f = 0; f < features; ++f) {
      std::copy_n(weights_.data() + view.weight_base + f * view.row_stride + a.offset, a.count,
                  out.weights.data() + f * a.count);
    }
    m.agents.push_back(std::move(out));
  }
  return m;
}

}  // namespace fsrl::trainer
