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
  // Expand the product dimension by dimension, in place from the back: after dimension i the
  // list holds every combination of the active cores of dimensions 0..i (dimension 0 slowest).
  std::uint32_t* idx = out.index.data();
  float* val = out.value.data();
  idx[0] = 0;
  val[0] = 1.0f;
  std::size_t count = 1;
  for (std::size_t i = 0; i < dims_.size(); ++i) {
    const Dim& d = dims_[i];
    const std::size_t n = n_active[i];
    const auto base = static_cast<std::uint32_t>(first[i] * d.stride);
    const auto stride = static_cast<std::uint32_t>(d.stride);
    if (!d.continuous) {
      for (std::size_t j = 0; j < count; ++j) idx[j] += base;
      continue;
    }
    const double* w = kv + d.offset;
    for (std::size_t j = count; j-- > 0;) {
      const std::uint32_t ij = idx[j] + base;
      const float vj = val[j];
      for (std::size_t k = n; k-- > 0;) {
        idx[j * n + k] = ij + static_cast<std::uint32_t>(k) * stride;
        val[j * n + k] = vj * static_cast<float>(w[k]);
      }
    }
    count *= n;
  }
  out.count = count;
  return DecideStatus::kOk;
}

namespace {

// One full tile of W actions: the accumulators stay in registers and each row chunk is read
// once. Per action the sum runs feature after feature, exactly as a plain loop would.
template <std::size_t W>
inline void accumulate_tile(const std::uint32_t* index, const float* value, std::size_t count,
                            const float* weights, std::size_t row_stride, float* q) noexcept {
  float acc[W] = {};
  for (std::size_t f = 0; f < count; ++f) {
    const float v = value[f];
    const float* row = weights + static_cast<std::size_t>(index[f]) * row_stride;
    for (std::size_t a = 0; a < W; ++a) acc[a] += v * row[a];
  }
  for (std::size_t a = 0; a < W; ++a) q[a] = acc[a];
}

void accumulate_tail(const std::uint32_t* index, const float* value, std::size_t count,
                     const float* weights, std::size_t row_stride, std::size_t width,
                     float* q) noexcept {
  float acc[16] = {};
  for (std::size_t f = 0; f < count; ++f) {
    const float v = value[f];
    const float* row = weights + static_cast<std::size_t>(index[f]) * row_stride;
    for (std::size_t a = 0; a < width; ++a) acc[a] += v * row[a];
  }
  for (std::size_t a = 0; a < width; ++a) q[a] = acc[a];
}

}  // namespace

// An AVX2 clone is picked at load time where the CPU has it. The file is compiled without
// floating-point contraction, so every clone computes the same bits (IEEE multiply, then add).
__attribute__((target_clones("avx2", "default"))) void accumulate_q(
    const SparseFeatures& features, const float* weights, std::size_t row_stride, std::size_t n,
    float* q) noexcept {
  const std::uint32_t* index = features.index.data();
  const float* value = features.value.data();
  const std::size_t count = features.count;
  std::size_t a0 = 0;
  for (; a0 + 64 <= n; a0 += 64) {
    accumulate_tile<64>(index, value, count, weights + a0, row_stride, q + a0);
  }
  for (; a0 + 16 <= n; a0 += 16) {
    accumulate_tile<16>(index, value, count, weights + a0, row_stride, q + a0);
  }
  if (a0 < n) accumulate_tail(index, value, count, weights + a0, row_stride, n - a0, q + a0);
}

}  // namespace fsrl
