#pragma once
/// @file
/// Sarsa(lambda) for one or several agents over shared sparse features (the paper's D-RL: one
/// agent per action dimension, acting in parallel on the same reward; or C-RL: one agent over
/// the joint actions). Agents that observe fewer state dimensions (ActionDim::observes) share
/// features with the agents that observe the same ones: a view, as in Policy.
///
/// Features and Q-values come from the runtime's own code (FeatureMap::compute_q, as decide()
/// calls it, over a fused weight matrix laid out exactly as Policy lays it out; accumulate_q for
/// the Q-values of a step's stored features), so a model written from these weights decides in
/// deployment exactly as it did in training, bit for bit.
///
/// Traces are sparse: per agent, a list of the (feature, action) pairs active recently, decayed
/// by gamma * lambda each step and dropped below the cut-off; replacing (max(e, phi)) by default,
/// accumulating (e + phi) as an option; phi is the feature as Q sees it, or, as an option, the
/// kernel product before the basis's normalisation (LearningParams::trace_features). Agent k
/// learns from its own reward r_k (all equal unless the task rewards agents apart). Per step:
///   delta_k = r_k + gamma Q_k(s', a'_k) - Q_k(s, a_k)   (no bootstrap at an ending, by default)
///   e_k <- gamma lambda e_k; e_k(f, a_k) <- max(e_k, phi_f) or e_k + phi_f for active f
///   w_k <- w_k + alpha delta_k e_k
/// (with frequency-adjusted coordination, LearningParams::coordination, alpha times
/// clamp(1 - min_k p_k, 1e-3, 1), p_k the probabilities of the transition's actions)
/// with Q_k(s, a_k) recomputed with the current weights. True online Sarsa(lambda) (van Seijen
/// et al., JMLR 2016, Algorithm 2), as an option, with x the active features of (s, a_k):
///   e_k <- gamma lambda e_k + (1 - alpha gamma lambda e_k.x) x       (dutch traces)
///   w_k <- w_k + alpha (delta_k + Q - Q_old) e_k - alpha (Q - Q_old) x
///   Q_old <- Q_k(s', a'_k) (0 at a terminal, and at an episode's start)
///
/// Thread safety: one Learner per trial. Not real-time (the trainer's).

#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "fsrl/error.h"
#include "fsrl/feature_map.h"
#include "fsrl/q_kernel.h"
#include "fsrl/model.h"
#include "fsrl/learning/problem.h"
#include "fsrl/learning/rng.h"

namespace fsrl::trainer {

/// A TD error that is not finite: the step size is too large for the features (e.g. unnormalised
/// Q). Its own type, so that an experiment can report a cell as diverged and go on.
class LearningDiverged : public Error {
 public:
  using Error::Error;
};


/// The schedule's factor at episode `episode` (0-based) of `episodes`: exp(-decay * episode /
/// episodes), or epsilon_factor^episode (LearningParams::exploration).
double schedule_factor(const LearningParams& p, std::int64_t episode, std::int64_t episodes);
/// Epsilon-greedy's rate at that episode: epsilon * schedule_factor.
double exploration_rate(const LearningParams& p, std::int64_t episode, std::int64_t episodes);
/// Softmax's temperature at that episode: temperature_floor + temperature * schedule_factor.
double softmax_temperature(const LearningParams& p, std::int64_t episode, std::int64_t episodes);

class Learner {
 public:
  /// The agents of `problem` on `plugin` (the actions' to_si factors set, as Scenario::bind
  /// does). @throws Error if the basis does not fit the plugin.
  /// @throws Error also for unnormalised trace features with true online traces.
  Learner(const LearningProblem& problem, std::shared_ptr<const BasisPlugin> plugin);

  /// One decision: each view's features and its agents' Q-values, the chosen actions.
  struct Step {
    struct View {
      SparseFeatures features;
      SparseFeatures unnormalised;  ///< the same features before normalising (trace option)
      std::vector<float> q;         ///< row_stride(view) values, the view's agents in order
      std::vector<double> state;    ///< the observed values (unused when all are observed)
    };
    std::vector<View> views;            ///< one per view; one when every agent sees everything
    std::vector<std::int32_t> actions;  ///< one per agent
    /// One per agent: the probability with which choose_softmax drew its action (what
    /// frequency-adjusted coordination reads; choose and greedy leave it as it was).
    std::vector<double> probabilities;
  };
  Step make_step() const;

  /// Features and Q-values of `state`. @throws fsrl::Error if the runtime refuses it.
  void evaluate(std::span<const double> state, Step& step) const;
  /// Epsilon-greedy per agent: each explores on its own coin; greedy ties go to the lowest index
  /// (greedy_action, the runtime's rule), or, with LearningParams::random_greedy_ties, to one of
  /// the tied actions drawn from `rng` (a draw only where two or more tie).
  void choose(Step& step, double epsilon, Rng& rng) const;
  /// Softmax per agent at temperature `temperature` > 0: action a with probability
  /// exp((Q(a) - max Q) / T) / sum, drawn with one uniform number u per agent as the first
  /// action whose cumulative weight reaches u times the sum (the prototypes'
  /// softmax_selection.m); each action's probability goes to step.probabilities.
  void choose_softmax(Step& step, double temperature, Rng& rng) const;
  /// Greedy per agent by the runtime's rule, whatever the learning options: what a model
  /// written from these weights decides.
  void greedy(Step& step) const;
  /// Agent k's Q-values in `step`.
  std::span<const float> q_values(const Step& step, std::size_t agent) const {
    const Agent& a = agents_[agent];
    return {step.views[a.view].q.data() + a.offset, a.count};
  }
  /// The command of the step's actions in SI units, one value per output.
  void command(const Step& step, std::span<double> out) const;

  /// Clears the traces.
  void begin_episode();
  /// The update for the transition from `s` (its features and actions) with one reward per
  /// agent to `next` (nullptr: no bootstrap, as at a terminal state).
  /// @throws Error if `rewards` has not one value per agent; LearningDiverged.
  void update(const Step& s, std::span<const double> rewards, const Step* next);

  const LearningParams& params() const { return params_; }
  std::size_t num_agents() const { return agents_.size(); }
  std::size_t num_outputs() const { return outputs_; }
  std::size_t num_views() const { return views_.size(); }
  std::size_t row_stride(std::size_t view = 0) const { return views_[view].row_stride; }
  const FeatureMap& features(std::size_t view = 0) const { return views_[view].map; }
  /// Where view `view`'s block starts in weights().
  std::size_t weight_base(std::size_t view = 0) const { return views_[view].weight_base; }
  /// Every view's fused weights [its features x its row stride] (padding columns stay 0), one
  /// block after the other (one block when every agent observes every dimension).
  std::vector<float>& weights() { return weights_; }
  const std::vector<float>& weights() const { return weights_; }
  /// Trace entries held now, over all agents.
  std::size_t trace_size() const;

  /// The learned policy as a model (state, basis, agents, weights; no provenance or golden
  /// examples yet).
  Model model() const;

 private:
  struct View {
    std::vector<std::size_t> dims;                  // observed dimensions, ascending
    bool all_dims = true;
    FeatureMap map;
    std::unique_ptr<FeatureMap> unnormalised_map;   // set for unnormalised trace features
    std::size_t row_stride = 0, weight_base = 0;
  };
  struct Agent {
    AgentActions actions;                  // layout (no weights), the commands it sets
    std::size_t view = 0;                  // which view's features and weights it uses
    std::size_t offset = 0, count = 0;     // its Q-values in the view's fused row
    struct Trace {
      std::uint32_t key;     // feature * count + action
      std::uint32_t weight;  // its weight's index: feature * row stride + offset + action
      float value;
    };
    std::vector<Trace> traces;
    std::vector<std::int32_t> slot;        // key -> index in traces, -1 if none
    double q_old = 0;                      // true online: Q(s', a') of the last update
  };
  void add_views(const LearningProblem& problem, const std::shared_ptr<const BasisPlugin>& plugin);

  BasisSpec basis_;
  std::vector<StateDim> state_;
  std::vector<View> views_;
  std::vector<Agent> agents_;
  std::size_t outputs_ = 0;
  std::vector<float> weights_;
  LearningParams params_;
  mutable std::vector<std::vector<float>> q_scratch_;  // per view
  mutable std::vector<double> softmax_scratch_;        // choose_softmax's cumulative weights
};

}  // namespace fsrl::trainer
