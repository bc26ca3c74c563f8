#pragma once
/// @file
/// A learning problem as plain data: the state model and basis, the agents and their actions,
/// the Sarsa(lambda) parameters. What Learner (sarsa.h) takes; a Lua scenario declares one
/// (scenario.h), C++ code and bindings build one directly. No Lua here. The problem checks
/// itself (validate): the one place where the parameters' ranges and the agents' layout are
/// decided, for the Lua parser, C++ tasks and the bindings alike.

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "fsrl/model.h"

namespace fsrl::trainer {

/// Limits of a scenario's declarations, checked before anything is allocated from them (with
/// the model format's kMaxFeatures and kMaxWeights, fsrl/model.h), so a declaration can neither
/// exhaust the trainer's memory nor describe a model that no runtime would load.
inline constexpr std::size_t kMaxActions = 4096;        ///< values of one agent
inline constexpr std::size_t kMaxJointActions = 65536;  ///< actions of a centralized agent
inline constexpr std::size_t kMaxDeclarations = 256;    ///< continuous, discrete and agent calls

/// One action dimension: an output of the environment and the values an agent picks from, in
/// the declared unit.
struct ActionDim {
  std::string name;  ///< the environment's output it sets, e.g. "vx"
  std::string unit;  ///< e.g. "mm/s"
  std::vector<double> values;
  double to_si = 1;  ///< factor from `unit` to the environment's SI unit (set by bind())
  /// Decentralized only: the state dimensions its agent observes, by name in the state's order;
  /// empty: all of them. An agent that observes fewer has features of its own (model format v2;
  /// e.g. the authors' own-axis Mountain Car agents, x and vx).
  std::vector<std::string> observes;
};

/// Sarsa(lambda) parameters; the defaults are the paper's Table 2. The options after `traces`
/// express the authors' MATLAB prototypes (repository dleottau/Thesis-DRL, 3D-MountainCar/);
/// their defaults keep this trainer's own choices.
struct LearningParams {
  double alpha = 0.1;
  double gamma = 0.99;
  double lambda = 0.9;
  /// How actions are chosen while learning: epsilon-greedy (the paper), or softmax (Boltzmann:
  /// action a with probability exp((Q(a) - max Q) / T) over the sum of those, T =
  /// temperature_floor + temperature * the schedule's factor; the authors' dribbling prototype,
  /// softmax_selection.m, has T = 1 + tau).
  enum class Selection { kEpsilonGreedy, kSoftmax };
  Selection selection = Selection::kEpsilonGreedy;
  /// The schedule of exploration per episode (schedule_factor): the paper's exp(-decay *
  /// episode / episodes), or the prototypes' geometric epsilon_factor^episode; it scales
  /// epsilon (exploration_rate) or the temperature (softmax_temperature).
  enum class Exploration { kExponential, kGeometric };
  Exploration exploration = Exploration::kExponential;
  double epsilon = 1;           ///< kEpsilonGreedy: at episode 0
  double decay = 15;            ///< kExponential
  double epsilon_factor = 0.99; ///< kGeometric: the factor per episode
  double temperature = 0;       ///< kSoftmax: tau at episode 0
  double temperature_floor = 1; ///< kSoftmax: T at tau = 0 (> 0)
  /// Eligibility traces (sarsa.h): replacing (the default), accumulating, or the dutch traces of
  /// true online Sarsa(lambda) (van Seijen et al., JMLR 17(145), 2016).
  enum class Traces { kReplacing, kAccumulating, kTrueOnline };
  Traces traces = Traces::kReplacing;
  /// What a trace adds for an active feature: its value as Q sees it (normalised by the sum of
  /// the features when the basis is), or the kernel product before that division (the
  /// prototypes' UpdateSARSA.m). Not with true online traces.
  enum class TraceFeatures { kAsQ, kUnnormalised };
  TraceFeatures trace_features = TraceFeatures::kAsQ;
  double trace_cutoff = 1e-3;   ///< traces below this are dropped (kept sparse)
  /// The TD target at an episode's end: at a terminal state (the task's terminal) and at the
  /// environment's step cap, r alone, or r + gamma Q(s', a') as at any other step (the
  /// prototypes bootstrap at both).
  bool bootstrap_at_terminal = false;
  bool bootstrap_at_cap = false;
  /// Greedy ties while learning: the lowest action index (the runtime's rule, greedy_action),
  /// or one of the tied actions uniformly at random (the prototypes' GetBestAction.m).
  bool random_greedy_ties = false;
  /// How the decentralized agents' steps are coordinated: independent learners (each takes
  /// alpha: the prototypes' MAapproach 0, DRL-Ind), or frequency-adjusted (MAapproach 1 of the
  /// dribbling prototype at e52059d, the DRL-CA: every agent's step of a transition is
  /// alpha * clamp(1 - min_k p_k, 1e-3, 1), p_k the probability with which agent k chose the
  /// action being updated: small only where every agent was sure of its action, so a joint
  /// action all agents keep taking moves the weights little). Softmax only (the probabilities
  /// are softmax's).
  enum class Coordination { kIndependent, kFrequencyAdjusted };
  Coordination coordination = Coordination::kIndependent;
  /// Every weight before learning (the prototypes' Q_INIT, 0 in all of them): Q starts at this
  /// value wherever the features sum to 1 (a normalised basis, a table of nearest nodes). A
  /// learner whose returns are negative finds every untried action better than those it tried
  /// while Q starts at 0.
  double initial_q = 0;
  std::int64_t episodes = 1500;
};

/// The problem: Learner's whole input besides the basis plugin.
struct LearningProblem {
  std::vector<StateDim> state;
  BasisSpec basis{"epanechnikov", 0.5, 3.0, true};
  bool centralized = false;        ///< one agent over the joint actions (C-RL), else one per output
  std::vector<ActionDim> actions;  ///< one per output, in the environment's output order
  /// Centralized: the joint action table, one row of values (declared units) per action; by
  /// default the product of the action dimensions' values.
  std::vector<std::vector<double>> joint_actions;
  LearningParams learning;
};

/// @throws Error naming the first parameter out of its range (alpha, gamma and lambda in (0, 1],
/// trace_cutoff in (0, 1), epsilon in [0, 1], decay >= 0, epsilon_factor in (0, 1] for the
/// geometric schedule, for softmax a finite temperature >= 0 and temperature_floor > 0,
/// episodes >= 1) or two options that do not go together (unnormalised
/// trace features with true online traces; frequency-adjusted coordination without softmax;
/// initial_q not a finite number within +-1e9), as
/// "learning: alpha must be in (0, 1]".
void validate(const LearningParams& params);

/// validate(problem.learning), the basis (sigma and width > 0) and the agents: at least one
/// action dimension, each with 1 to kMaxActions finite values and a name of its own; joint
/// actions only for a centralized problem, each row one value per dimension, at most
/// kMaxJointActions of them (or of the product of the dimensions' values); observes only for a
/// decentralized one. The state's own rules are the runtime's (FeatureMap).
/// @throws Error naming what is wrong.
void validate(const LearningProblem& problem);

/// One agent's actions: the model's agent layout (name, outputs, units, action values; no
/// weights) and, per output, which of the environment's commands it sets and its factor to SI.
struct AgentActions {
  fsrl::Agent layout;
  std::vector<std::size_t> output_index;
  std::vector<double> to_si;
  /// Writes the command of action `action` (< layout.num_actions()) into `command` (SI units, the
  /// environment's output order). Real-time: no allocation.
  void command(std::size_t action, std::span<double> command) const;
};

/// The agents of `problem`, without a Learner: one per action dimension in their order (D-RL),
/// or one named "joint" over the joint actions (C-RL: the joint table, or by default the product
/// of the dimensions' values, the first dimension varying slowest).
std::vector<AgentActions> agent_actions(const LearningProblem& problem);

}  // namespace fsrl::trainer
