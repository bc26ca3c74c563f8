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
};

/// Sarsa(lambda) parameters; the defaults are the paper's Table 2.
struct LearningParams {
  double alpha = 0.1;
  double gamma = 0.99;
  double lambda = 0.9;
  double decay = 15;            ///< epsilon = exp(-decay * episode / episodes)
  /// Eligibility traces (sarsa.h): replacing (the default), accumulating, or the dutch traces of
  /// true online Sarsa(lambda) (van Seijen et al., JMLR 17(145), 2016).
  enum class Traces { kReplacing, kAccumulating, kTrueOnline };
  Traces traces = Traces::kReplacing;
  double trace_cutoff = 1e-3;   ///< traces below this are dropped (kept sparse)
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
