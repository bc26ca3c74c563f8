#include "fsrl/feature_map.h"

#include <algorithm>
#include <cmath>

#include "fsrl/error.h"
#include "simd_clones.h"

namespace fsrl {
namespace {

// Added before truncating to an integer so that truncation rounds down like floor().
constexpr double kTruncationOffset = 1024.0;
constexpr std::int64_t kTruncationOffsetInt = 1024;

// One step of the in-place product expansion: entry j becomes entries j*n .. j*n+n-1, written
// from the back so that nothing is overwritten before it is read. N > 0 fixes n at compile time
// (small counts unrolled: a vectorised loop of 3 costs more than it saves), C > 0 the count;
// 0 reads them.
template <typename T, std::size_t N, std::size_t C = 0>
inline void expand(T* v, std::size_t count, std::size_t n, const T* w) noexcept {
  if constexpr (N > 0) n = N;
  if constexpr (C > 0) count = C;
  for (std::size_t j = count; j-- > 0;) {
    const T vj = v[j];
    for (std::size_t k = n; k-- > 0;) v[j * n + k] = vj * w[k];
  }
}

template <typename T>
void expand_any(T* v, std::size_t count, std::size_t n, const T* w) noexcept {
  switch (n) {
    case 1: break;
    case 2: expand<T, 2>(v, count, n, w); break;
    case 3: expand<T, 3>(v, count, n, w); break;
    case 4: expand<T, 4>(v, count, n, w); break;
    default: expand<T, 0>(v, count, n, w); break;
  }
}

constexpr std::size_t power(std::size_t base, std::size_t exponent) {
  return exponent == 0 ? 1 : base * power(base, exponent - 1);
}

// The expansion over continuous dimensions I .. NC - 1, each a window of W (at kw + I * W),
// every count known at compile time: the same products in the same order as expand_any's.
template <std::size_t W, std::size_t I, std::size_t NC>
inline void expand_windows(float* v, const float* kw) noexcept {
  if constexpr (I < NC) {
    expand<float, W, power(W, I)>(v, 0, W, kw + I * W);
    expand_windows<W, I + 1, NC>(v, kw);
  }
}

}  // namespace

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

DecideStatus check_state_value(const StateDim& d, double value) noexcept {
  if (!std::isfinite(value)) return DecideStatus::kNonFiniteState;
  if (d.kind == StateDim::Kind::kDiscrete &&
      (!(value >= 0.0 && value < static_cast<double>(d.count)) || value != std::floor(value))) {
    return DecideStatus::kBadDiscreteValue;
  }
  return DecideStatus::kOk;
}

FeatureMap::FeatureMap(std::vector<StateDim> state, const BasisSpec& basis,
                       std::shared_ptr<const BasisPlugin> plugin)
    : shape_{basis.sigma, basis.width}, normalised_(basis.normalised), plugin_(std::move(plugin)) {
  validate_state_space(state);
  plugin_->validate_shape(shape_);
  radius_ = plugin_->support_radius(shape_);
  finite_radius_ = std::isfinite(radius_);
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
    // The window of cores a state can activate: an open interval of length 2r holds at most
    // ceil(2r) integers; all of them for a full-support kernel.
    d.window = !d.continuous ? 1
               : finite_radius_
                   ? std::min<std::size_t>(static_cast<std::size_t>(s.count),
                                           static_cast<std::size_t>(std::ceil(2.0 * radius_)))
                   : static_cast<std::size_t>(s.count);
  }
  num_features_ = stride;
  // Index offsets of every feature of the window product relative to the window's first core:
  // the same for every state, so a decision only adds its base index.
  pattern_.assign(1, 0);
  for (Dim& d : dims_) {
    if (!d.continuous) continue;
    d.offset = scratch_size_;
    scratch_size_ += d.window;
    std::vector<std::uint32_t> grown;
    for (std::uint32_t p : pattern_) {
      for (std::size_t t = 0; t < d.window; ++t) {
        grown.push_back(p + static_cast<std::uint32_t>(t * d.stride));
      }
    }
    pattern_ = std::move(grown);
  }
  window_features_ = pattern_.size();
  std::size_t windows_of_3 = 0, continuous = 0;
  for (const Dim& d : dims_) {
    continuous += d.continuous;
    windows_of_3 += d.continuous && d.window == 3;
  }
  three_windows_of_3_ = continuous == 3 && windows_of_3 == 3;
}

SparseFeatures FeatureMap::make_buffers() const {
  SparseFeatures f;
  f.index.resize(window_features_);
  f.value.resize(window_features_);
  f.scratch_x.resize(scratch_size_);
  f.scratch_k.resize(scratch_size_);
  f.scratch_w.resize(scratch_size_);
  return f;
}

// An AVX2 clone on x86-64, as accumulate_q has (simd_clones.h).
FSRL_SIMD_CLONES DecideStatus FeatureMap::compute(std::span<const double> state, SparseFeatures& out) const noexcept {
  // Three continuous dimensions with windows of 3 cores (the paper's layout under any finite
  // kernel of width 3 spacings): every loop of the computation unrolled.
  return three_windows_of_3_ ? compute_with<3, 3>(state, out) : compute_with<0, 0>(state, out);
}

template <std::size_t W, std::size_t NC>
__attribute__((always_inline)) inline DecideStatus FeatureMap::compute_with(std::span<const double> state, SparseFeatures& out) const noexcept {
  if (state.size() != dims_.size()) return DecideStatus::kWrongStateSize;
  if (out.index.size() < window_features_ || out.value.size() < window_features_ ||
      out.scratch_x.size() < scratch_size_ || out.scratch_k.size() < scratch_size_ ||
      out.scratch_w.size() < scratch_size_) {
    return DecideStatus::kWorkspaceMismatch;
  }
  double* x = out.scratch_x.data();
  std::size_t base = 0;  // index of the window's first feature
  for (std::size_t i = 0; i < dims_.size(); ++i) {
    const Dim& d = dims_[i];
    const double s = state[i];
    if (!std::isfinite(s)) return DecideStatus::kNonFiniteState;
    if (!d.continuous) {
      // Range first, so that the integer conversion below is defined.
      if (!(s >= 0.0 && s < static_cast<double>(d.count)) ||
          s != static_cast<double>(static_cast<std::int64_t>(s))) {
        return DecideStatus::kBadDiscreteValue;
      }
      base += static_cast<std::size_t>(s) * d.stride;
      continue;
    }
    const double pos = (std::clamp(s, d.min, d.max) - d.min) * d.inv_spacing;
    // First core of the window: the lowest k with pos - k < radius, guessed by truncation of a
    // value made positive (no floor() in SSE2) and settled with the very comparison the
    // kernel's support makes, then moved down if the window would run past the last core.
    // Every core with a non-zero value lies in the window; the kernel gives 0 to the others.
    std::int64_t k0 = 0;
    if (finite_radius_) {
      const double guess = pos - radius_ + 1.0 + kTruncationOffset;
      k0 = guess > kTruncationOffset ? static_cast<std::int64_t>(guess) - kTruncationOffsetInt : 0;
      if (k0 > 0 && pos - static_cast<double>(k0 - 1) < radius_) --k0;
      if (pos - static_cast<double>(k0) >= radius_) ++k0;
      k0 = std::min<std::int64_t>(k0, d.count - static_cast<std::int64_t>(d.window));
    }
    base += static_cast<std::size_t>(k0) * d.stride;
    for (std::size_t t = 0; t < (W > 0 ? W : d.window); ++t) {
      x[d.offset + t] = pos - static_cast<double>(k0 + static_cast<std::int64_t>(t));
    }
  }
  // One batched plugin call for all continuous dimensions.
  double* kv = out.scratch_k.data();
  float* kw = out.scratch_w.data();
  if (scratch_size_ > 0 && plugin_->evaluate(shape_, x, kv, scratch_size_) != 0) {
    return DecideStatus::kPluginFailed;
  }
  // Equation 3's normaliser is the product of the per-dimension sums: one division.
  double product_of_sums = 1.0;
  for (const Dim& d : dims_) {
    if (!d.continuous) continue;
    double sum = 0.0;
    for (std::size_t t = 0; t < (W > 0 ? W : d.window); ++t) {
      sum += kv[d.offset + t];
      kw[d.offset + t] = static_cast<float>(kv[d.offset + t]);
    }
    if (!(sum > 0.0) || !std::isfinite(sum)) return DecideStatus::kPluginFailed;
    product_of_sums *= sum;
  }
  float* val = out.value.data();
  val[0] = normalised_ ? static_cast<float>(1.0 / product_of_sums) : 1.0f;
  if constexpr (W > 0) {
    expand_windows<W, 0, NC>(val, kw);
  } else {
    std::size_t count = 1;
    for (const Dim& d : dims_) {
      if (!d.continuous) continue;
      expand_any(val, count, d.window, kw + d.offset);
      count *= d.window;
    }
  }
  const std::size_t features = W > 0 ? power(W, NC) : window_features_;
  const auto b = static_cast<std::uint32_t>(base);
  std::uint32_t* __restrict idx = out.index.data();
  const std::uint32_t* __restrict pattern = pattern_.data();
  for (std::size_t f = 0; f < features; ++f) idx[f] = b + pattern[f];
  out.count = features;
  return DecideStatus::kOk;
}

}  // namespace fsrl
