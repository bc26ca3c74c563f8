#include "fsrl/policy.h"

#include <atomic>
#include <cfloat>

#include <cmath>
#include <cstdlib>
#include <cstring>

#include "fsrl/error.h"
#include "fsrl/model_file.h"
#include "fsrl/q_kernel.h"
#include "fsrl/signature.h"
#include "fsrl/staged_file.h"
#include "format.h"
#include "q_kernel_inline.h"
#include "fsrl/text.h"

namespace fsrl {

namespace {

std::uint64_t next_policy_id() {
  static std::atomic<std::uint64_t> next{1};
  return next.fetch_add(1, std::memory_order_relaxed);
}

}  // namespace

void Policy::View::AlignedFree::operator()(float* p) const { std::free(p); }

Policy::View::View(std::vector<std::size_t> dims, bool all_dims, FeatureMap features)
    : dims_(std::move(dims)), all_dims_(all_dims), features_(std::move(features)) {}

Policy::Policy(Model model, std::shared_ptr<const BasisPlugin> plugin, std::size_t max_decision_cost)
    : model_(std::move(model)), plugin_(std::move(plugin)), id_(next_policy_id()),
      total_actions_(model_.total_actions()) {
  const std::size_t dims = model_.state.size();
  std::vector<bool> observed(dims, false);
  for (Model::ObservedSet& set : model_.observed_sets()) {
    std::vector<StateDim> state;
    for (std::size_t i : set.dims) {
      state.push_back(model_.state[i]);
      observed[i] = true;
    }
    const bool all = set.dims.size() == dims;
    View view(std::move(set.dims), all, FeatureMap(state, model_.basis, plugin_));
    for (std::size_t k : set.agents) {
      view.column_.push_back(view.row_stride_);  // the view's actions so far
      view.row_stride_ += model_.agents[k].num_actions();
    }
    view.agents_ = std::move(set.agents);
    views_.push_back(std::move(view));
  }
  for (std::size_t k = 0; k < model_.agents.size(); ++k) {
    q_offset_.push_back(k == 0 ? 0 : q_offset_[k - 1] + q_count_[k - 1]);
    q_count_.push_back(model_.agents[k].num_actions());
  }
  for (std::size_t i = 0; i < dims; ++i) {
    if (!observed[i]) unobserved_.push_back(i);
  }
  std::string what;  // the cost's terms, for the message
  for (View& view : views_) {
    const std::size_t actions = view.row_stride_;
    view.row_stride_ = (actions + kRowAlign - 1) / kRowAlign * kRowAlign;
    decision_cost_ += view.features_.max_active() * actions;  // each bounded: no overflow
    what += (what.empty() ? "" : " + ") + std::to_string(view.features_.max_active()) +
            " active features x " + std::to_string(actions) + " actions";
  }
  if (decision_cost_ > max_decision_cost) {
    throw Error("policy: a decision would cost " + std::to_string(decision_cost_) +
                " multiply-adds (" + what + ", kernel '" + plugin_->name() +
                "'), more than the budget of " + std::to_string(max_decision_cost) +
                " (Policy::Options::max_decision_cost; serve --max-decision-cost)");
  }
  layout_ = {dims, total_actions_, model_.agents.size(), views_.size()};
  for (const View& view : views_) {
    layout_.insert(layout_.end(), {view.features_.num_features(), view.features_.max_active(),
                                   view.row_stride_, view.all_dims_ ? 0 : view.dims_.size()});
  }
  for (View& view : views_) {
    const std::size_t rows = view.features_.num_features();
    void* mem = std::aligned_alloc(64, rows * view.row_stride_ * sizeof(float));
    if (mem == nullptr) throw Error("policy: cannot allocate the fused weight matrix");
    view.weights_.reset(static_cast<float*>(mem));
    float* fused = view.weights_.get();
    std::memset(fused, 0, rows * view.row_stride_ * sizeof(float));
    for (std::size_t i = 0; i < view.agents_.size(); ++i) {
      const Agent& a = model_.agents[view.agents_[i]];
      const std::size_t n = a.num_actions();
      for (std::size_t f = 0; f < rows; ++f) {
        std::memcpy(fused + f * view.row_stride_ + view.column_[i], a.weights.data() + f * n,
                    n * sizeof(float));
      }
    }
  }
}

std::uint64_t fused_weight_floats(const Model& model) {
  std::uint64_t floats = 0;  // with the agents' weights within kMaxWeights, well below 2^64
  for (const Model::ObservedSet& set : model.observed_sets()) {
    std::uint64_t actions = 0;
    for (std::size_t k : set.agents) actions += model.agents[k].num_actions();
    const std::uint64_t stride = (actions + kRowAlign - 1) / kRowAlign * kRowAlign;
    floats += static_cast<std::uint64_t>(model.num_features(set.agents[0])) * stride;
  }
  return floats;
}

void check_fused_weight_floats(const Model& model) {
  const std::uint64_t floats = fused_weight_floats(model);
  if (floats > kMaxFusedWeights) {
    throw Error("/agents: the fused weights of the agents' views would take " +
                std::to_string(floats) + " floats with each view's rows padded to " +
                std::to_string(kRowAlign) + ", more than the limit of " +
                std::to_string(kMaxFusedWeights) + " (agents that observe the same dimensions share a view)");
  }
}

std::shared_ptr<const Policy> Policy::create(Model model, std::shared_ptr<const BasisPlugin> plugin,
                                             const Options& options) {
  model.validate();
  check_fused_weight_floats(model);
  if (plugin == nullptr) throw Error("policy: no basis plugin given");
  const bool mismatch = plugin->name() != model.basis.kernel;
  if (mismatch && !options.allow_kernel_mismatch) {
    throw Error("policy: the model was trained with kernel '" + model.basis.kernel +
                "' but plugin '" + plugin->path() + "' provides '" + plugin->name() +
                "' (an explicit kernel override is needed to use it)");
  }
  std::shared_ptr<const Policy> policy(
      new Policy(std::move(model), std::move(plugin), options.max_decision_cost));
  if (options.verify_golden && !mismatch) policy->verify_golden(options.golden_tolerance);
  return policy;
}

std::shared_ptr<const Policy> Policy::load_trusted(const std::string& model_path) {
  Model model = read_model_file(model_path);
  auto plugin = BasisPlugin::find(model.basis.kernel);
  try {
    return create(std::move(model), std::move(plugin));
  } catch (const Error& e) {
    throw Error(model_path + ": " + e.what());
  }
}

std::shared_ptr<const Policy> Policy::load(const std::string& model_path, const TrustedKeys& trusted) {
  const auto model_file = StagedFile::copy(model_path, kMaxModelFileBytes);
  trusted.verify_beside(*model_file);
  Model model = read_model_file(model_file->copy_path());
  const auto plugin_file = StagedFile::copy(BasisPlugin::locate(model.basis.kernel), BasisPlugin::kMaxFileBytes);
  trusted.verify_beside(*plugin_file);
  auto plugin = BasisPlugin::load_staged(*plugin_file);
  try {
    return create(std::move(model), std::move(plugin));
  } catch (const Error& e) {
    throw Error(escape_text(model_path) + ": " + e.what());
  }
}

// Each golden Q-value binds on its own: its tolerance scales with the magnitudes that enter it
// (the sum of |w * phi| over its active features), so no weight elsewhere in the file widens it.
void Policy::verify_golden(double tolerance) const {
  const GoldenExamples& g = model_.golden;
  const std::size_t dims = model_.state.size();
  Workspace ws(*this);
  std::vector<double> magnitude(total_actions_);
  for (std::size_t r = 0; r < g.count(dims); ++r) {
    const std::string at = "/golden example " + std::to_string(r);
    const DecideStatus st = decide(*this, {g.states.data() + r * dims, dims}, ws);
    if (st != DecideStatus::kOk) throw Error("policy: " + at + ": " + to_string(st));
    std::fill(magnitude.begin(), magnitude.end(), 0.0);
    for (std::size_t v = 0; v < views_.size(); ++v) {
      const View& view = views_[v];
      const SparseFeatures& f = ws.features(v);
      for (std::size_t i = 0; i < f.count; ++i) {
        const float* row = view.weights() + static_cast<std::size_t>(f.index[i]) * view.row_stride();
        for (std::size_t j = 0; j < view.agents().size(); ++j) {
          const std::size_t k = view.agents()[j];
          for (std::size_t a = 0; a < q_count_[k]; ++a) {
            magnitude[q_offset_[k] + a] += std::abs(static_cast<double>(row[view.column(j) + a]) *
                                                    static_cast<double>(f.value[i]));
          }
        }
      }
    }
    for (std::size_t a = 0; a < total_actions_; ++a) {
      const double want = g.q_values[r * total_actions_ + a];
      const double got = ws.q_values()[a];
      const double tol = tolerance * std::max(magnitude[a], static_cast<double>(FLT_MIN));
      if (!(std::abs(got - want) <= tol)) {
        throw Error("policy: " + at + ": plugin '" + escape_text(plugin_->path()) +
                    "' gives Q[" + std::to_string(a) + "] = " + format_number(got) +
                    ", the model expects " + format_number(want) + " (tolerance " +
                    format_number(tol) + ")");
      }
    }
    for (std::size_t k = 0; k < num_agents(); ++k) {
      if (ws.actions()[k] != g.actions[r * num_agents() + k]) {
        throw Error("policy: " + at + ": agent '" + model_.agents[k].name + "' chooses action " +
                    std::to_string(ws.actions()[k]) + ", the model expects " +
                    std::to_string(g.actions[r * num_agents() + k]));
      }
    }
  }
}

Workspace::Workspace(const Policy& policy)
    : layout_(policy.layout()),
      made_for_(policy.id()),
      total_actions_(policy.total_actions()),
      actions_(policy.num_agents(), 0),
      packed_q_(policy.num_views() > 1 ? policy.total_actions() : 0, 0.0f) {
  for (std::size_t v = 0; v < policy.num_views(); ++v) {
    const Policy::View& view = policy.view(v);
    views_.push_back({view.features().make_buffers(),
                      std::vector<double>(view.all_dims() ? 0 : view.dims().size(), 0.0),
                      std::vector<float>(view.row_stride(), 0.0f)});
  }
}

const SparseFeatures& Workspace::no_features() noexcept {
  static const SparseFeatures none;
  return none;
}

DecideStatus decide(const Policy& policy, std::span<const double> state, Workspace& ws) noexcept {
  if (!ws.fits(policy)) return DecideStatus::kWorkspaceMismatch;
  if (policy.num_views() == 1 && policy.view(0).all_dims()) {  // every v1 model
    const Policy::View& view = policy.view(0);
    Workspace::ViewBuffers& b = ws.views_[0];
    const DecideStatus st =  // the workspace fits
        view.features().compute_q_fitting(state, b.features, view.weights(), view.row_stride(), b.q.data());
    if (st != DecideStatus::kOk) return st;
    for (std::size_t k = 0; k < policy.num_agents(); ++k) {
      ws.actions_[k] = static_cast<std::int32_t>(
          detail::greedy_index(b.q.data() + policy.q_offset(k), policy.num_actions(k)));
    }
    return DecideStatus::kOk;
  }
  if (state.size() != policy.model().state.size()) return DecideStatus::kWrongStateSize;
  // Every value first, so that a state is refused whichever view would meet its flaw.
  for (std::size_t v = 0; v < policy.num_views(); ++v) {
    const Policy::View& view = policy.view(v);
    Workspace::ViewBuffers& b = ws.views_[v];
    std::span<const double> seen = state;
    if (!view.all_dims()) {
      for (std::size_t j = 0; j < view.dims().size(); ++j) b.state[j] = state[view.dims()[j]];
      seen = b.state;
    }
    const DecideStatus st = view.features().compute_fitting(seen, b.features);
    if (st != DecideStatus::kOk) return st;
  }
  // A value of a dimension that no agent observes must still be one the state space allows.
  for (std::size_t i : policy.unobserved()) {
    const DecideStatus st = check_state_value(policy.model().state[i], state[i]);
    if (st != DecideStatus::kOk) return st;
  }
  float* q = ws.views_.size() == 1 ? ws.views_[0].q.data() : ws.packed_q_.data();
  for (std::size_t v = 0; v < policy.num_views(); ++v) {
    const Policy::View& view = policy.view(v);
    Workspace::ViewBuffers& b = ws.views_[v];
    accumulate_q(b.features, view.weights(), view.row_stride(), b.q.data());
    if (ws.views_.size() == 1) continue;  // the agents' columns are their offsets
    for (std::size_t j = 0; j < view.agents().size(); ++j) {
      const std::size_t k = view.agents()[j];
      std::memcpy(q + policy.q_offset(k), b.q.data() + view.column(j),
                  policy.num_actions(k) * sizeof(float));
    }
  }
  for (std::size_t k = 0; k < policy.num_agents(); ++k) {
    ws.actions_[k] = static_cast<std::int32_t>(detail::greedy_index(q + policy.q_offset(k), policy.num_actions(k)));
  }
  return DecideStatus::kOk;
}

GoldenExamples compute_golden_examples(const Policy& policy, std::span<const double> states) {
  const std::size_t dims = policy.model().state.size();
  if (dims == 0 || states.size() % dims != 0) {
    throw Error("golden examples: " + std::to_string(states.size()) +
                " values do not form rows of " + std::to_string(dims));
  }
  GoldenExamples g;
  Workspace ws(policy);
  for (std::size_t r = 0; r < states.size() / dims; ++r) {
    const auto row = states.subspan(r * dims, dims);
    const DecideStatus st = decide(policy, row, ws);
    if (st != DecideStatus::kOk) {
      throw Error("golden examples: state " + std::to_string(r) + ": " + to_string(st));
    }
    g.states.insert(g.states.end(), row.begin(), row.end());
    for (float q : ws.q_values()) g.q_values.push_back(q);
    g.actions.insert(g.actions.end(), ws.actions().begin(), ws.actions().end());
  }
  return g;
}

}  // namespace fsrl
