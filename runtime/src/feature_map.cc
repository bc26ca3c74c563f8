#include "fsrl/feature_map.h"

#include <algorithm>
#include <cmath>

#include "fsrl/error.h"
#include "fsrl/q_kernel.h"
#include "q_kernel_inline.h"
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
// every count known at compile time: the same products in the same order as expand_any's, each
// level into a new array (kept in registers) instead of in place. `v` holds the W^I products
// of the dimensions before I; the W^NC products land in `out`.
template <std::size_t W, std::size_t I, std::size_t NC>
inline void expand_windows(const float* v, const float* kw, float* out) noexcept {
  constexpr std::size_t n = power(W, I);
  if constexpr (I + 1 == NC) {
    for (std::size_t j = 0; j < n; ++j) {
      for (std::size_t k = 0; k < W; ++k) out[j * W + k] = v[j] * kw[I * W + k];
    }
  } else {
    float next[n * W];
    for (std::size_t j = 0; j < n; ++j) {
      for (std::size_t k = 0; k < W; ++k) next[j * W + k] = v[j] * kw[I * W + k];
    }
    expand_windows<W, I + 1, NC>(next, kw, out);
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

namespace {
// The one test of a state value: finite, and for a discrete dimension (`discrete_count` > 0) one
// of its integers 0 .. discrete_count - 1.
DecideStatus value_status(double value, double discrete_count) noexcept {
  if (!std::isfinite(value)) return DecideStatus::kNonFiniteState;
  if (discrete_count > 0.0 &&
      (!(value >= 0.0 && value < discrete_count) || value != std::floor(value))) {
    return DecideStatus::kBadDiscreteValue;
  }
  return DecideStatus::kOk;
}
}  // namespace

DecideStatus check_state_value(const StateDim& d, double value) noexcept {
  return value_status(value, d.kind == StateDim::Kind::kDiscrete ? static_cast<double>(d.count) : 0.0);
}

FeatureMap::FeatureMap(std::vector<StateDim> state, const BasisSpec& basis,
                       std::shared_ptr<const BasisPlugin> plugin)
    : shape_{basis.sigma, basis.width}, normalised_(basis.normalised), plugin_(std::move(plugin)) {
  validate_state_space(state);
  plugin_->validate_shape(shape_);
  radius_ = plugin_->support_radius(shape_);
  finite_radius_ = std::isfinite(radius_);
  guess_shift_ = kTruncationOffset + 1.0 - radius_;
  std::vector<std::size_t> strides(state.size());
  std::size_t stride = 1;
  for (std::size_t i = state.size(); i-- > 0;) {
    strides[i] = stride;
    stride *= static_cast<std::size_t>(state[i].count);
  }
  num_features_ = stride;
  // Index offsets of every feature of the window product relative to the window's first core:
  // the same for every state, so a decision only adds its base index.
  pattern_.assign(1, 0);
  for (std::size_t i = 0; i < state.size(); ++i) {
    const StateDim& s = state[i];
    if (s.kind == StateDim::Kind::kDiscrete) {
      discrete_count_.push_back(static_cast<double>(s.count));
      indicators_.push_back({i, strides[i], static_cast<double>(s.count)});
      continue;
    }
    discrete_count_.push_back(0.0);
    // The window of cores a state can activate: an open interval of length 2r holds at most
    // ceil(2r) integers; all of them for a full-support kernel.
    const std::size_t window =
        finite_radius_ ? std::min<std::size_t>(static_cast<std::size_t>(s.count),
                                               static_cast<std::size_t>(std::ceil(2.0 * radius_)))
                       : static_cast<std::size_t>(s.count);
    windows_.push_back({s.min, s.max, 1.0 / s.spacing(),
                        static_cast<std::int64_t>(s.count) - static_cast<std::int64_t>(window), i,
                        strides[i], window, scratch_size_});
    scratch_size_ += window;
    std::vector<std::uint32_t> grown;
    for (std::uint32_t p : pattern_) {
      for (std::size_t t = 0; t < window; ++t) {
        grown.push_back(p + static_cast<std::uint32_t>(t * strides[i]));
      }
    }
    pattern_ = std::move(grown);
  }
  window_features_ = pattern_.size();
  three_windows_of_3_ =
      windows_.size() == 3 && std::all_of(windows_.begin(), windows_.end(),
                                          [](const Window& w) { return w.window == 3; });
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

bool FeatureMap::fits(const SparseFeatures& out) const noexcept {
  return out.index.size() >= window_features_ && out.value.size() >= window_features_ &&
         out.scratch_x.size() >= scratch_size_ && out.scratch_k.size() >= scratch_size_ &&
         out.scratch_w.size() >= scratch_size_;
}

DecideStatus FeatureMap::compute(std::span<const double> state, SparseFeatures& out) const noexcept {
  if (state.size() != discrete_count_.size()) return DecideStatus::kWrongStateSize;
  if (!fits(out)) return DecideStatus::kWorkspaceMismatch;
  return compute_fitting(state, out);
}

// value_status accepts exactly the values kernels_with's test accepts (for a value in a
// discrete range, being an integer is the same test either way), so this finds a flaw in every
// state that test refused.
DecideStatus FeatureMap::first_flaw(std::span<const double> state) const noexcept {
  for (std::size_t i = 0; i < state.size(); ++i) {
    const DecideStatus st = value_status(state[i], discrete_count_[i]);
    if (st != DecideStatus::kOk) return st;
  }
  return DecideStatus::kOk;
}

// An AVX2 clone on x86-64, as accumulate_q has (simd_clones.h).
FSRL_SIMD_CLONES DecideStatus FeatureMap::compute_fitting(std::span<const double> state, SparseFeatures& out) const noexcept {
  // Three continuous dimensions with windows of 3 cores (the paper's layout under any finite
  // kernel of width 3 spacings): every loop of the computation unrolled.
  return three_windows_of_3_ ? compute_with<3, 3>(state, out) : compute_with<0, 0>(state, out);
}

DecideStatus FeatureMap::compute_q(std::span<const double> state, SparseFeatures& out,
                                   const float* weights, std::size_t row_stride, float* q) const noexcept {
  if (state.size() != discrete_count_.size()) return DecideStatus::kWrongStateSize;
  if (!fits(out)) return DecideStatus::kWorkspaceMismatch;
  return compute_q_fitting(state, out, weights, row_stride, q);
}

FSRL_SIMD_CLONES DecideStatus FeatureMap::compute_q_fitting(std::span<const double> state, SparseFeatures& out,
                                                            const float* weights, std::size_t row_stride,
                                                            float* q) const noexcept {
  if (three_windows_of_3_) {
    switch (row_stride) {
      case 16: return compute_q_with<16>(state, out, weights, q);
      case 32: return compute_q_with<32>(state, out, weights, q);
      case 48: return compute_q_with<48>(state, out, weights, q);
      case 64: return compute_q_with<64>(state, out, weights, q);
      default: break;
    }
  }
  const DecideStatus st = three_windows_of_3_ ? compute_with<3, 3>(state, out) : compute_with<0, 0>(state, out);
  if (st == DecideStatus::kOk) accumulate_q(out, weights, row_stride, q);
  return st;
}

template <std::size_t W, std::size_t NC>
inline DecideStatus FeatureMap::compute_with(std::span<const double> state, SparseFeatures& out) const noexcept {
  Kernels k{};
  const DecideStatus st = kernels_with<W, NC>(state, out, k);
  if (st != DecideStatus::kOk) return st;
  const Window* win = windows_.data();
  const std::size_t nc = NC > 0 ? NC : windows_.size();
  const float* kw = out.scratch_w.data();
  float* val = out.value.data();
  if constexpr (W > 0) {
    expand_windows<W, 0, NC>(&k.norm, kw, val);
  } else {
    val[0] = k.norm;
    std::size_t features = 1;
    for (std::size_t j = 0; j < nc; ++j) {
      expand_any(val, features, win[j].window, kw + win[j].offset);
      features *= win[j].window;
    }
  }
  write_indices<W, NC>(k.base, out);
  return DecideStatus::kOk;
}

template <std::size_t W>
inline DecideStatus FeatureMap::compute_q_with(std::span<const double> state, SparseFeatures& out,
                                               const float* weights, float* q) const noexcept {
  Kernels k{};
  const DecideStatus st = kernels_with<3, 3>(state, out, k);
  if (st != DecideStatus::kOk) return st;
  const std::size_t step[3] = {windows_[0].stride * W, windows_[1].stride * W, windows_[2].stride * W};
  detail::accumulate_windows_of_3<W>(out.scratch_w.data(), k.norm, weights + k.base * W, step,
                                     out.value.data(), q);
  write_indices<3, 3>(k.base, out);
  return DecideStatus::kOk;
}

template <std::size_t W, std::size_t NC>
inline void FeatureMap::write_indices(std::size_t base, SparseFeatures& out) const noexcept {
  const std::size_t features = W > 0 ? power(W, NC) : window_features_;
  const auto b = static_cast<std::uint32_t>(base);
  std::uint32_t* __restrict idx = out.index.data();
  const std::uint32_t* __restrict pattern = pattern_.data();
  for (std::size_t f = 0; f < features; ++f) idx[f] = b + pattern[f];
  out.count = features;
}

template <std::size_t W, std::size_t NC>
inline DecideStatus FeatureMap::kernels_with(std::span<const double> state, SparseFeatures& out,
                                             Kernels& k) const noexcept {
  const std::size_t dims = discrete_count_.size();
  if (state.size() != dims) return DecideStatus::kWrongStateSize;
  // Every value finite and each discrete one one of its integers, tested without branches
  // (a discrete value's test refuses NaN and infinities too; a continuous one is tested where
  // its window is found, before the kernel sees it); a refused state is looked at again for its
  // first flaw. (A value out of a discrete range is replaced by 0 before the integer
  // conversion, which is then defined.)
  bool ok = true;
  std::size_t base = 0;  // index of the window's first feature
  for (const Indicator& d : indicators_) {
    const double s = state[d.dim];
    const auto value = static_cast<std::int64_t>(s >= 0.0 && s < d.count ? s : 0.0);
    ok &= static_cast<double>(value) == s;  // false for NaN, for a value out of range and for a fraction
    base += static_cast<std::size_t>(value) * d.stride;
  }
  const Window* win = windows_.data();
  const std::size_t nc = NC > 0 ? NC : windows_.size();
  double* x = out.scratch_x.data();
  for (std::size_t j = 0; j < nc; ++j) {
    const Window& d = win[j];
    ok &= std::isfinite(state[d.dim]);
    // (NaN stays NaN here: every comparison below is false, and no conversion sees it.)
    const double pos = (std::clamp(state[d.dim], d.min, d.max) - d.min) * d.inv_spacing;
    // First core of the window: the lowest k with pos - k < radius, guessed by truncation of a
    // value made positive (no floor() in SSE2), pos - radius + 1 + kTruncationOffset rounded
    // once, and settled with the very comparison the kernel's support makes (the guess is at
    // most one core off, the rounding being far below one), then moved down if the window
    // would run past the last core.
    // Every core with a non-zero value lies in the window; the kernel gives 0 to the others.
    std::int64_t k0 = 0;
    if (finite_radius_) {
      const double guess = pos + guess_shift_;
      k0 = guess > kTruncationOffset ? static_cast<std::int64_t>(guess) - kTruncationOffsetInt : 0;
      if (k0 > 0 && pos - static_cast<double>(k0 - 1) < radius_) --k0;
      if (pos - static_cast<double>(k0) >= radius_) ++k0;
      k0 = std::min(k0, d.last_first);
    }
    base += static_cast<std::size_t>(k0) * d.stride;
    double* xd = x + (W > 0 ? j * W : d.offset);
    for (std::size_t t = 0; t < (W > 0 ? W : d.window); ++t) {
      xd[t] = pos - static_cast<double>(k0 + static_cast<std::int64_t>(t));
    }
  }
  if (!ok) return first_flaw(state);
  // One batched plugin call for all continuous dimensions.
  const std::size_t scratch = W > 0 ? W * NC : scratch_size_;
  double* kv = out.scratch_k.data();
  float* kw = out.scratch_w.data();
  if (scratch > 0 && plugin_->evaluate(shape_, x, kv, scratch) != 0) {
    return DecideStatus::kPluginFailed;
  }
  for (std::size_t i = 0; i < scratch; ++i) kw[i] = static_cast<float>(kv[i]);
  // Equation 3's normaliser is the product of the per-dimension sums: one division.
  double product_of_sums = 1.0;
  for (std::size_t j = 0; j < nc; ++j) {
    const double* kd = kv + (W > 0 ? j * W : win[j].offset);
    double sum = 0.0;
    for (std::size_t t = 0; t < (W > 0 ? W : win[j].window); ++t) sum += kd[t];
    if (!(sum > 0.0) || !std::isfinite(sum)) return DecideStatus::kPluginFailed;
    product_of_sums *= sum;
  }
  k.norm = normalised_ ? static_cast<float>(1.0 / product_of_sums) : 1.0f;
  k.base = base;
  return DecideStatus::kOk;
}

}  // namespace fsrl
