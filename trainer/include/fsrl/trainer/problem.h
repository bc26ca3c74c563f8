#pragma once
/// @file
/// A learning problem as plain data: the state model and basis, the agents and their actions,
/// the Sarsa(lambda) parameters. What Learner (sarsa.h) takes; a Lua scenario declares one
/// (scenario.h), C++ code and bindings build one directly. No Lua here.

#include <cstdint>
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
  /// Exploration per episode (exploration_rate): the paper's epsilon * exp(-decay * episode /
  /// episodes), or the prototypes' geometric epsilon * epsilon_factor^episode.
  enum class Exploration { kExponential, kGeometric };
  Exploration exploration = Exploration::kExponential;
  double epsilon = 1;           ///< at episode 0
  double decay = 15;            ///< kExponential
  double epsilon_factor = 0.99; ///< kGeometric: the factor per episode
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

}  // namespace fsrl::trainer
