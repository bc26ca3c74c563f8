#pragma once
/// @file
/// A loaded policy (immutable snapshot: model + basis plugin + fused weights) and the
/// per-caller Workspace that a decision writes into. The MuJoCo mjModel/mjData split.
///
/// The agents that observe the same state dimensions form a view: one feature map and one fused
/// weight matrix. Every agent of a v1 model observes every dimension, so such a policy has one
/// view and a decision computes the features once for all agents (the paper's D-RL). A v2 model
/// whose agents observe different dimensions (the own-axis Mountain Car) has one view per set.
///
/// Thread safety: a Policy is immutable after create(); any number of threads may decide() on
/// one Policy at once, each with its own Workspace. A Workspace must not be shared between
/// threads that decide at the same time.
///
/// Real-time safety: decide() allocates nothing, takes no lock, throws nothing and performs no
/// I/O; the data it reads and writes was written by create() and Workspace's constructor, so it
/// takes no page fault unless memory was paged out (tests/runtime/decide_alloc_test.cc counts
/// malloc and mutex calls and the thread's page faults). Loading and create() are not real-time
/// safe.

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "fsrl/decide_status.h"
#include "fsrl/feature_map.h"
#include "fsrl/model.h"
#include "fsrl/export.h"

namespace fsrl {

class Workspace;
class TrustedKeys;

class FSRL_API Policy {
 public:
  struct Options {
    /// Accept a plugin whose kernel name differs from the model's (e.g. to try a kernel the
    /// model was not trained with). The golden examples are then not checked.
    bool allow_kernel_mismatch = false;
    /// Recompute the model's golden examples and refuse the policy if they differ.
    bool verify_golden = true;
    /// Each golden Q-value must match within tolerance * (the sum of |w * phi| over the active
    /// features that enter it): a bound of its own, which no other weight widens.
    double golden_tolerance = 1e-5;
    /// The cost budget of one decision: active features (the window the plugin's support
    /// gives) x actions, in multiply-adds. The paper's D-RL layout with a finite kernel costs
    /// 27 x 48 = 1,296, its C-RL layout (4,080 joint actions) with the full Gaussian
    /// 2,145 x 4,080 = 8.75 million; a model over the budget is
    /// refused before its weights are copied (raise it for deliberate dense baselines).
    std::size_t max_decision_cost = std::size_t{1} << 25;
  };

  /// Validates `model`, binds it to `plugin` and, by default, proves with the golden examples
  /// that the plugin evaluates the model as its producer did.
  /// @throws Error naming what does not fit.
  static std::shared_ptr<const Policy> create(Model model,
                                              std::shared_ptr<const BasisPlugin> plugin,
                                              const Options& options);
  static std::shared_ptr<const Policy> create(Model model,
                                              std::shared_ptr<const BasisPlugin> plugin) {
    return create(std::move(model), std::move(plugin), Options{});
  }
  /// Reads `model_path` as untrusted input and binds it to the installed plugin of its kernel:
  /// the file is staged once (a private copy), checked in the validator child, where a file that
  /// crashes, hangs or exhausts libhdf5 is refused (fsrl/isolated_check.h), and read here from
  /// the same copy; the plugin likewise. This is load_untrusted(model_path, "") of
  /// fsrl/untrusted_load.h: a crafted file is an Error, never a crash of this process. It
  /// spawns the validator (fsrl-validate, beside the runtime library) twice.
  /// @throws Error naming the file and the reason.
  static std::shared_ptr<const Policy> load(const std::string& model_path);
  /// Reads and binds `model_path` in this process, without the child: for files you made or
  /// checked yourself (`fsrl-runtime check`), where the child's cost matters. libhdf5 parses
  /// the file here, so a crafted one can crash the process (libhdf5's own security policy says
  /// so). The file is opened once and read from memory (fsrl/model_file.h). @throws Error
  static std::shared_ptr<const Policy> load_trusted(const std::string& model_path);
  /// The model and the plugin each need a valid signature beside them (`FILE.sig`) from one of
  /// `trusted` (fsrl/signature.h). Each file is staged once and its private copy verified
  /// before anything parses or loads it, so libhdf5 sees only bytes a trusted key signed; then
  /// read in this process (deploy_options.trusted_keys in untrusted_load.h also isolates).
  /// @throws Error naming the file and what is wrong with its signature.
  static std::shared_ptr<const Policy> load(const std::string& model_path, const TrustedKeys& trusted);

  /// Agents that observe the same dimensions, with their features and fused weights.
  class View {
   public:
    /// The observed dimensions, ascending indices into the model's state.
    const std::vector<std::size_t>& dims() const { return dims_; }
    /// True if dims() is the whole state (decide passes the state on without gathering it).
    bool all_dims() const { return all_dims_; }
    const FeatureMap& features() const { return features_; }
    /// The view's agents, ascending.
    const std::vector<std::size_t>& agents() const { return agents_; }
    /// Agent agents()[i]'s first column in a row of weights().
    std::size_t column(std::size_t i) const { return column_[i]; }
    /// Row stride of weights(): the view's actions rounded up to kRowAlign floats.
    std::size_t row_stride() const { return row_stride_; }
    /// The fused weights [features().num_features() x row_stride()], 64-byte aligned.
    const float* weights() const { return weights_.get(); }

   private:
    friend class Policy;
    struct AlignedFree {
      void operator()(float* p) const;
    };
    View(std::vector<std::size_t> dims, bool all_dims, FeatureMap features);
    std::vector<std::size_t> dims_;
    bool all_dims_;
    FeatureMap features_;
    std::vector<std::size_t> agents_, column_;
    std::size_t row_stride_ = 0;
    std::unique_ptr<float[], AlignedFree> weights_;
  };

  const Model& model() const { return model_; }
  const BasisPlugin& plugin() const { return *plugin_; }
  std::size_t num_views() const { return views_.size(); }
  const View& view(std::size_t v) const { return views_[v]; }
  /// Active features x actions over all views: what one decision multiplies and adds.
  std::size_t decision_cost() const { return decision_cost_; }
  std::size_t num_agents() const { return model_.agents.size(); }
  std::size_t total_actions() const { return total_actions_; }
  /// Offset of agent k's Q-values in the fused Q-value vector.
  std::size_t q_offset(std::size_t agent) const { return q_offset_[agent]; }
  /// Agent k's number of actions (kept: Agent::num_actions() divides).
  std::size_t num_actions(std::size_t agent) const { return q_count_[agent]; }
  /// Value of output p of agent k's action a (e.g. vx in mm/s).
  double action_value(std::size_t agent, std::size_t action, std::size_t output) const {
    const Agent& a = model_.agents[agent];
    return a.action_values[action * a.num_outputs() + output];
  }
  /// The dimensions no agent observes (empty for a v1 model); decide still checks their values.
  const std::vector<std::size_t>& unobserved() const { return unobserved_; }
  /// The sizes a Workspace is made from (dimensions, actions, agents, views and each view's
  /// features, window, row stride and gathered values): equal layouts take the same workspace.
  const std::vector<std::size_t>& layout() const { return layout_; }
  /// This policy's number, unique in the process (never reused, unlike an address).
  std::uint64_t id() const { return id_; }

 private:
  Policy(Model model, std::shared_ptr<const BasisPlugin> plugin, std::size_t max_decision_cost);
  void verify_golden(double tolerance) const;

  Model model_;
  std::shared_ptr<const BasisPlugin> plugin_;
  std::vector<View> views_;
  std::vector<std::size_t> unobserved_;
  std::vector<std::size_t> layout_;
  std::uint64_t id_;
  std::size_t total_actions_;
  std::size_t decision_cost_ = 0;
  std::vector<std::size_t> q_offset_, q_count_;
};

/// Caller-owned buffers of one decision. Construct once per thread (allocates), reuse forever.
class FSRL_API Workspace {
 public:
  explicit Workspace(const Policy& policy);

  /// True if this workspace was sized for a policy with the same layout as `policy`.
  bool fits(const Policy& policy) const {
    return made_for_ == policy.id() || layout_ == policy.layout();  // the first: one comparison
  }

  /// Results of the last successful decide().
  std::span<const std::int32_t> actions() const { return actions_; }
  /// Every agent's Q-values, agent after agent (Policy::q_offset).
  std::span<const float> q_values() const { return {q_data(), total_actions_}; }
  /// Agent `agent`'s Q-values of the last decision. Empty, as decide() refuses the pair, if this
  /// workspace does not fit `policy` or the policy has no such agent: never another buffer's.
  std::span<const float> q_values(const Policy& policy, std::size_t agent) const {
    if (agent >= policy.num_agents() || !fits(policy)) return {};
    return {q_data() + policy.q_offset(agent), policy.num_actions(agent)};
  }
  /// The active features of view `view` in the last decision; no features (count 0) for a view
  /// this workspace does not have.
  const SparseFeatures& features(std::size_t view = 0) const {
    return view < views_.size() ? views_[view].features : no_features();
  }

 private:
  friend DecideStatus decide(const Policy&, std::span<const double>, Workspace&) noexcept;
  struct ViewBuffers {
    SparseFeatures features;
    std::vector<double> state;  // the observed values, gathered (empty when all are observed)
    std::vector<float> q;       // the view's row_stride Q-values
  };
  static const SparseFeatures& no_features() noexcept;
  // One view: its Q-values are the agents' (the v1 case, no copy); else they are packed here.
  const float* q_data() const { return views_.size() == 1 ? views_[0].q.data() : packed_q_.data(); }
  std::vector<std::size_t> layout_;  // Policy::layout() of the policy it was made for
  std::uint64_t made_for_;           // and its Policy::id()
  std::size_t total_actions_;
  std::vector<std::int32_t> actions_;
  std::vector<ViewBuffers> views_;
  std::vector<float> packed_q_;
};

/// One decision: per view the features once and the Q-values of its agents in one fused sparse
/// pass (one view for a v1 model), then the greedy action of each agent (lowest index among
/// equal maxima). Results land in `ws`.
/// Real-time safe and thread-safe as stated at the top of this file.
FSRL_API DecideStatus decide(const Policy& policy, std::span<const double> state, Workspace& ws) noexcept;

/// Floats of the fused weight blocks a Policy lays out for `model`: per view (the agents that
/// observe the same dimensions) its features x its actions rounded up to kRowAlign. Needs only
/// the state, the agents' observed dimensions and action tables, not their weights.
FSRL_API std::uint64_t fused_weight_floats(const Model& model);
/// Throws Error if fused_weight_floats(model) exceeds kMaxFusedWeights, naming both.
FSRL_API void check_fused_weight_floats(const Model& model);

/// Golden examples for `states` ([G x dims]) as `policy` computes them, for model producers.
/// @throws Error if a state is invalid.
FSRL_API GoldenExamples compute_golden_examples(const Policy& policy, std::span<const double> states);

}  // namespace fsrl
