#include "fsrl/policy.h"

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
#include "fsrl/text.h"

namespace fsrl {

void Policy::AlignedFree::operator()(float* p) const { std::free(p); }

Policy::Policy(Model model, std::shared_ptr<const BasisPlugin> plugin, std::size_t max_decision_cost)
    : model_(std::move(model)),
      features_(model_.state, model_.basis, std::move(plugin)),
      total_actions_(model_.total_actions()),
      row_stride_((total_actions_ + kRowAlign - 1) / kRowAlign * kRowAlign) {
  const std::size_t cost = features_.max_active() * total_actions_;  // both bounded: no overflow
  if (cost > max_decision_cost) {
    throw Error("policy: a decision would cost " + std::to_string(cost) + " multiply-adds (" +
                std::to_string(features_.max_active()) + " active features with kernel '" +
                features_.plugin().name() + "' x " + std::to_string(total_actions_) +
                " actions), more than the budget of " + std::to_string(max_decision_cost) +
                " (Policy::Options::max_decision_cost; serve --max-decision-cost)");
  }
  const std::size_t rows = features_.num_features();
  void* mem = std::aligned_alloc(64, rows * row_stride_ * sizeof(float));
  if (mem == nullptr) throw Error("policy: cannot allocate the fused weight matrix");
  fused_.reset(static_cast<float*>(mem));
  std::memset(fused_.get(), 0, rows * row_stride_ * sizeof(float));
  std::size_t offset = 0;
  for (const Agent& a : model_.agents) {
    const std::size_t n = a.num_actions();
    q_offset_.push_back(offset);
    q_count_.push_back(n);
    for (std::size_t f = 0; f < rows; ++f) {
      std::memcpy(fused_.get() + f * row_stride_ + offset, a.weights.data() + f * n,
                  n * sizeof(float));
    }
    offset += n;
  }
}

std::shared_ptr<const Policy> Policy::create(Model model, std::shared_ptr<const BasisPlugin> plugin,
                                             const Options& options) {
  model.validate();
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

std::shared_ptr<const Policy> Policy::load(const std::string& model_path) {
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
    const SparseFeatures& f = ws.features();
    for (std::size_t i = 0; i < f.count; ++i) {
      const float* row = fused_weights() + static_cast<std::size_t>(f.index[i]) * row_stride();
      for (std::size_t a = 0; a < total_actions_; ++a) {
        magnitude[a] += std::abs(static_cast<double>(row[a]) * static_cast<double>(f.value[i]));
      }
    }
    for (std::size_t a = 0; a < total_actions_; ++a) {
      const double want = g.q_values[r * total_actions_ + a];
      const double got = ws.q_values()[a];
      const double tol = tolerance * std::max(magnitude[a], static_cast<double>(FLT_MIN));
      if (!(std::abs(got - want) <= tol)) {
        throw Error("policy: " + at + ": plugin '" + escape_text(features_.plugin().path()) +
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
    : num_dims_(policy.model().state.size()),
      num_features_(policy.features().num_features()),
      total_actions_(policy.total_actions()),
      actions_(policy.num_agents(), 0),
      q_(policy.row_stride(), 0.0f),
      features_(policy.features().make_buffers()) {}

bool Workspace::fits(const Policy& policy) const {
  return num_dims_ == policy.model().state.size() &&
         num_features_ == policy.features().num_features() &&
         total_actions_ == policy.total_actions() && actions_.size() == policy.num_agents() &&
         features_.index.size() >= policy.features().max_active();
}

DecideStatus decide(const Policy& policy, std::span<const double> state, Workspace& ws) noexcept {
  if (!ws.fits(policy)) return DecideStatus::kWorkspaceMismatch;
  const DecideStatus st = policy.features().compute(state, ws.features_);
  if (st != DecideStatus::kOk) return st;
  accumulate_q(ws.features_, policy.fused_weights(), policy.row_stride(), ws.q_.data());
  for (std::size_t k = 0; k < policy.num_agents(); ++k) {
    ws.actions_[k] = static_cast<std::int32_t>(
        greedy_action(ws.q_.data() + policy.q_offset(k), policy.num_actions(k)));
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
