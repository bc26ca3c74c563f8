#pragma once
/// @file
/// The in-memory form of a policy model (file format v1 and v2, docs/model-format.md): plain data that
/// the trainer fills and the runtime validates. A Model says nothing about how to evaluate a
/// kernel; a Policy (policy.h) binds it to a basis plugin.

#include <cstdint>
#include <map>
#include <string>
#include <variant>
#include <vector>
#include "fsrl/export.h"

namespace fsrl {

inline constexpr const char* kModelSchemaName = "fsrl.policy";
/// The newest file format this build reads and writes. A model whose agents all observe every
/// state dimension is written as version 1 (byte for byte what earlier builds wrote); version 2
/// adds each agent's observed dimensions.
inline constexpr std::int32_t kModelSchemaVersion = 2;

/// One dimension of the state space.
struct StateDim {
  enum class Kind { kContinuous, kDiscrete };
  std::string name;  ///< e.g. "rho"
  std::string unit;  ///< e.g. "mm"; empty for discrete dimensions
  Kind kind = Kind::kContinuous;
  double min = 0.0;  ///< continuous: lowest centre; discrete: 0
  double max = 0.0;  ///< continuous: highest centre; discrete: count - 1
  /// continuous: number of cores (1-D basis functions) evenly spaced on [min, max], >= 2;
  /// discrete: number of values 0..count-1, >= 1.
  std::int32_t count = 0;

  /// Centre spacing delta of a continuous dimension: (max - min) / (count - 1).
  double spacing() const { return (max - min) / static_cast<double>(count - 1); }
};

/// The basis: which 1-D kernel, and its shape in units of the centre spacing.
struct BasisSpec {
  std::string kernel;     ///< plugin kernel name, e.g. "epanechnikov"
  double sigma = 0.5;     ///< the paper's Table 2: 0.5 delta
  double width = 3.0;     ///< the paper's Table 2: 3 delta
  bool normalised = true; ///< equations 2 and 3: divide by the sum of the features
};

/// One learning agent: its actions and weights. A D-RL agent drives one output (vx); a C-RL agent
/// drives several at once, each action being a row of the action table.
struct Agent {
  std::string name;                       ///< e.g. "vx", or "joint" for C-RL
  std::vector<std::string> outputs;       ///< names of the outputs this agent sets, P >= 1
  std::vector<std::string> output_units;  ///< one unit per output
  /// Action table, row-major [num_actions x P]: action a sets output p to values[a * P + p].
  std::vector<double> action_values;
  /// The state dimensions this agent observes, as ascending indices into Model::state, fewer
  /// than all of them (format v2: e.g. the authors' own-axis Mountain Car agents, x and vx only);
  /// empty: every dimension (each agent of a v1 file). The agent's features are the product
  /// over its observed dimensions alone.
  std::vector<std::size_t> observes;
  /// Weights, row-major [its features x num_actions], float32 as in the paper's Table 3.
  std::vector<float> weights;

  std::size_t num_outputs() const { return outputs.size(); }
  std::size_t num_actions() const {
    return outputs.empty() ? 0 : action_values.size() / outputs.size();
  }
};

/// Typed, free-form provenance values.
using ProvenanceValue = std::variant<std::string, std::int64_t, double>;

/// States with the Q-values and greedy actions the model's producer computed for them; a loader
/// recomputes them to prove that a plugin evaluates this model as its producer did.
struct GoldenExamples {
  std::vector<double> states;        ///< [G x num_dims]
  std::vector<double> q_values;      ///< [G x total actions of all agents, agent after agent]
  std::vector<std::int32_t> actions; ///< [G x num_agents], greedy action indices
  std::size_t count(std::size_t num_dims) const {
    return num_dims == 0 ? 0 : states.size() / num_dims;
  }
};

/// The format's rule for names (state dimensions, agents, outputs, the kernel, provenance keys):
/// 1 to kMaxStringLength characters of [A-Za-z0-9_.-].
FSRL_API bool is_model_name(const std::string& s);

/// Checks the state-space rules of the format alone. @throws Error naming the field.
FSRL_API void validate_state_space(const std::vector<StateDim>& state);

struct FSRL_API Model {
  std::vector<StateDim> state;
  BasisSpec basis;
  std::vector<Agent> agents;
  std::map<std::string, ProvenanceValue> provenance;
  GoldenExamples golden;

  /// Number of features of an agent that observes every dimension: the product over dimensions
  /// of their counts (row-major layout, the last dimension varying fastest).
  std::size_t num_features() const;
  /// The dimensions agent k observes (all of them, in order, when Agent::observes is empty).
  std::vector<std::size_t> observed(std::size_t agent) const;
  /// Number of agent k's features: the product of its observed dimensions' counts.
  std::size_t num_features(std::size_t agent) const;
  /// 1 if every agent observes every dimension, else 2.
  std::int32_t schema_version() const;
  /// The agents that observe the same dimensions (a Policy's views), each set once, in the order
  /// of the first agent that observes it; the agents of a set ascending.
  struct ObservedSet {
    std::vector<std::size_t> dims;
    std::vector<std::size_t> agents;
  };
  std::vector<ObservedSet> observed_sets() const;
  /// Sum of the agents' action counts: the length of the fused Q-value vector.
  std::size_t total_actions() const;

  /// Checks every invariant of the format (docs/model-format.md, "Validation"), naming the field
  /// that breaks one. @throws Error
  void validate() const;
};

/// Limits that keep a hostile file from making the loader allocate absurd amounts.
inline constexpr std::size_t kMaxStateDims = 16;
inline constexpr std::size_t kMaxAgents = 64;
inline constexpr std::size_t kMaxFeatures = std::size_t{1} << 24;
inline constexpr std::size_t kMaxWeights = std::size_t{1} << 28;  // 1 GiB of float32
inline constexpr std::size_t kMaxGolden = 1024;
inline constexpr std::size_t kMaxStringLength = 256;
/// Largest size of the fused weight blocks a Policy lays out for a model (each view's rows
/// padded to 16 floats, fsrl/policy.h): 2 GiB of float32, which no version 1 model within
/// kMaxWeights reaches; agents split over many views with few actions each could pad far more.
inline constexpr std::size_t kMaxFusedWeights = std::size_t{2} * kMaxWeights;
/// Largest magnitude of a weight, action value, golden state or Q-value: far above anything a
/// bounded reward produces, low enough that 2^24 features cannot overflow a float32 sum.
inline constexpr double kMaxMagnitude = 1e15;

}  // namespace fsrl
