#include "fsrl/feature_map.h"

#include <algorithm>
#include <cmath>

#include "fsrl/error.h"

namespace fsrl {

const char* to_string(DecideStatus status) {
  switch (status) {
    case DecideStatus::kOk: return "ok";
    case DecideStatus::kWrongStateSize: return "state has the wrong number of values";
    case DecideStatus::kNonFiniteState: return "state value is NaN or infinite";
    case DecideStatus::kBadDiscreteValue: return "discrete state value is not one of its values";
    case DecideStatus::kWorkspaceMismatch: return "workspace was made for another layout";
    case DecideStatus::kPluginFailed: return "basis plugin failed";
  }
  return "unknown status";
}

FeatureMap::FeatureMap(std::vector<StateDim> state, const BasisSpec& basis,
                       std::shared_ptr<const BasisPlugin> plugin)
    : shape_{basis.sigma, basis.width}, normalised_(basis.normalised), plugin_(std::move(plugin)) {
  validate_state_space(state);
  plugin_->validate_shape(shape_);
  radius_ = plugin_->support_radius(shape_);
  dims_.resize(state.size());
  std::size_t stride = 1;
  for (std::size_t i = state.size(); i-- > 0;) {
    const StateDim& s = state[i];
    Dim& d = dims_[i];
    d.continuous = s.kind == StateDim::Kind::kContinuous;
    d.min = s.min;
    d.max = s.max;
    d.count = s.count;
    d.inv_spacing = d.continuous ? 1.0 / s.spacing() : 1.0;
    d.stride = stride;
    stride *= static_cast<std::size_t>(s.count);
    // An open interval of length 2r holds at most ceil(2r) integers.
    d.capacity = !d.continuous ? 1
                 : std::isfinite(radius_)
                     ? std::min<std::size_t>(static_cast<std::size_t>(s.count),
                                             static_cast<std::size_t>(std::ceil(2.0 * radius_)))
                     : static_cast<std::size_t>(s.count);
  }
  num_features_ = stride;
  for (Dim& d : dims_) {
    d.offset = scratch_size_;
    scratch_size_ += d.capacity;
    max_active_ *= d.capacity;
  }
}

SparseFeatures FeatureMap::make_buffers() const {
  SparseFeatures f;
  f.index.resize(max_active_);
  f.value.resize(max_active_);
  f.scratch_x.resize(scratch_size_);
  f.scratch_k.resize(scratch_size_);
  return f;
}

DecideStatus FeatureMap::compute(std::span<const double> state, SparseFeatures& out) const noexcept {
  if (state.size() != dims_.size()) return DecideStatus::kWrongStateSize;
  if (out.index.size() < max_active_ || out.value.size() < max_active_ ||
      out.scratch_x.size() < scratch_size_ || out.scratch_k.size() < scratch_size_) {
    return DecideStatus::kWorkspaceMismatch;
  }
  // Active core ranges per dimension: first core and number of cores. At most kMaxStateDims.
  std::size_t first[kMaxStateDims];
  std::size_t n_active[kMaxStateDims];
  double* x = out.scratch_x.data();
  std::size_t n_x = 0;
  for (std::size_t i = 0; i < dims_.size(); ++i) {
    const Dim& d = dims_[i];
    const double s = state[i];
    if (!std::isfinite(s)) return DecideStatus::kNonFiniteState;
    if (!d.continuous) {
      if (s != std::floor(s) || s < 0.0 || s >= static_cast<double>(d.count)) {
        return DecideStatus::kBadDiscreteValue;
      }
      first[i] = static_cast<std::size_t>(s);
      n_active[i] = 1;
      continue;
    }
    const double pos = (std::clamp(s, d.min, d.max) - d.min) * d.inv_spacing;
    const double last = static_cast<double>(d.count - 1);
    // Cores k with |pos - k| < radius.
    const double lo = std::isfinite(radius_) ? std::max(0.0, std::floor(pos - radius_) + 1.0) : 0.0;
    const double hi = std::isfinite(radius_) ? std::min(last, std::ceil(pos + radius_) - 1.0) : last;
    first[i] = static_cast<std::size_t>(lo);
    n_active[i] = static_cast<std::size_t>(hi - lo) + 1;
    if (n_active[i] > d.capacity) n_active[i] = d.capacity;
    for (std::size_t k = 0; k < n_active[i]; ++k) {
      x[d.offset + k] = pos - (lo + static_cast<double>(k));
    }
    n_x = d.offset + n_active[i];
  }
  // One batched plugin call for all continuous dimensions (unused slots are harmless).
  double* kv = out.scratch_k.data();
  if (n_x > 0 && plugin_->evaluate(shape_, x, kv, n_x) != 0) return DecideStatus::kPluginFailed;
  for (std::size_t i = 0; i < dims_.size(); ++i) {
    const Dim& d = dims_[i];
    if (!d.continuous) continue;
    double sum = 0.0;
    for (std::size_t k = 0; k < n_active[i]; ++k) sum += kv[d.offset + k];
    if (!(sum > 0.0) || !std::isfinite(sum)) return DecideStatus::kPluginFailed;
    if (normalised_) {
      const double inv = 1.0 / sum;
      for (std::size_t k = 0; k < n_active[i]; ++k) kv[d.offset + k] *= inv;
    }
  }
  // Odometer over the product of the active ranges.
  std::size_t digit[kMaxStateDims] = {};
  std::size_t count = 0;
  const std::size_t n_dims = dims_.size();
  for (;;) {
    std::size_t index = 0;
    double value = 1.0;
    for (std::size_t i = 0; i < n_dims; ++i) {
      const Dim& d = dims_[i];
      index += (first[i] + digit[i]) * d.stride;
      if (d.continuous) value *= kv[d.offset + digit[i]];
    }
    out.index[count] = static_cast<std::uint32_t>(index);
    out.value[count] = static_cast<float>(value);
    ++count;
    std::size_t i = n_dims;
    while (i-- > 0) {
      if (++digit[i] < n_active[i]) break;
      digit[i] = 0;
    }
    if (i == static_cast<std::size_t>(-1)) break;
  }
  out.count = count;
  return DecideStatus::kOk;
}

void accumulate_q(const SparseFeatures& features, const float* weights, std::size_t row_stride,
                  std::size_t n, float* __restrict q) noexcept {
  for (std::size_t a = 0; a < n; ++a) q[a] = 0.0f;
  for (std::size_t f = 0; f < features.count; ++f) {
    const float v = features.value[f];
    const float* __restrict row = weights + static_cast<std::size_t>(features.index[f]) * row_stride;
    for (std::size_t a = 0; a < n; ++a) q[a] += v * row[a];
  }
}

}  // namespace fsrl
