#pragma once
/// @file
/// From a state to its sparse feature vector (the paper's equation 3): the separable product of
/// 1-D kernels, one per continuous dimension, times a one-hot indicator per discrete dimension.
/// Only the features that can be non-zero are produced: a fixed window of cores per continuous
/// dimension (3 for a finite-support kernel of width 3 spacings, so 27 for the paper's layout;
/// a core of the window outside the kernel's support gets value 0).
///
/// Feature index: row-major over the state dimensions in their declared order, the last varying
/// fastest. Normalised bases divide each dimension's 1-D values by their sum, which makes the
/// features sum to 1 exactly as equation 2 divides by the sum of all features.

#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "fsrl/basis_plugin.h"
#include "fsrl/decide_status.h"
#include "fsrl/model.h"
#include "fsrl/export.h"

namespace fsrl {

class Policy;
class Workspace;
// policy.h: a decision computes its features through FeatureMap's private entry for its own
// workspace's buffers.
FSRL_API DecideStatus decide(const Policy& policy, std::span<const double> state, Workspace& ws) noexcept;

/// Caller-owned buffers for one feature computation. Sized once; reused without allocating.
struct SparseFeatures {
  std::vector<std::uint32_t> index;  ///< feature indices, capacity max_active() of the map
  std::vector<float> value;          ///< their values (0 at the edge of a kernel's support)
  std::size_t count = 0;             ///< number of valid entries in index/value
  std::vector<double> scratch_x;     ///< kernel arguments of every dimension's window
  std::vector<double> scratch_k;     ///< kernel values
  std::vector<float> scratch_w;      ///< kernel values as float
};

/// Whether `value` is a value of dimension `d`: finite, and for a discrete dimension one of its
/// integers (what compute() checks of every dimension it maps). Real-time safe.
FSRL_API DecideStatus check_state_value(const StateDim& d, double value) noexcept;

/// Immutable once built; compute() and compute_q() are thread-safe on a shared FeatureMap with
/// per-thread SparseFeatures (and, for compute_q, per-thread Q-values).
class FSRL_API FeatureMap {
 public:
  /// @throws Error if the basis does not fit (see BasisPlugin::validate_shape).
  FeatureMap(std::vector<StateDim> state, const BasisSpec& basis,
             std::shared_ptr<const BasisPlugin> plugin);

  std::size_t num_dims() const { return discrete_count_.size(); }
  std::size_t num_features() const { return num_features_; }
  /// Number of features compute() produces for any state: the product of the per-dimension
  /// windows (3 x 3 x 3 = 27 for the paper's layout with a finite kernel of width 3, all
  /// 2145 of a phase with the full Gaussian). Features outside a kernel's support get value 0.
  std::size_t max_active() const { return window_features_; }
  const BasisPlugin& plugin() const { return *plugin_; }
  const std::shared_ptr<const BasisPlugin>& plugin_ptr() const { return plugin_; }

  /// Buffers sized for this map.
  SparseFeatures make_buffers() const;

  /// Computes the features of `state` that can be non-zero. Continuous values outside
  /// [min, max] are clamped to the range. A state with a non-finite value or a discrete value
  /// that is not one of its integers is refused with the status of its first such value, in
  /// the state's order. Real-time safe: no allocation, no lock, no exception.
  DecideStatus compute(std::span<const double> state, SparseFeatures& out) const noexcept;

  /// compute(), then accumulate_q(out, weights, row_stride, q) (fsrl/q_kernel.h): the same
  /// features and the same bits, in one pass where the layout has three continuous windows of 3
  /// cores and row_stride is 16, 32, 48 or 64 (the products go straight into the accumulation
  /// instead of through `out`). q is written only if the state is accepted. Real-time safe.
  DecideStatus compute_q(std::span<const double> state, SparseFeatures& out, const float* weights,
                         std::size_t row_stride, float* q) const noexcept;

 private:
  // A continuous dimension and the window of cores a state can activate in it.
  struct Window {
    double min, max, inv_spacing;
    std::int64_t last_first;  // count - window: the highest first core of the window
    std::size_t dim;          // its index in the state
    std::size_t stride;       // index stride of this dimension
    std::size_t window;       // cores a state can activate
    std::size_t offset;       // offset into the scratch buffers
  };
  // A discrete dimension: one feature block per value.
  struct Indicator {
    std::size_t dim, stride;
    double count;  // of its values
  };
  friend DecideStatus decide(const Policy&, std::span<const double>, Workspace&) noexcept;
  // True if `out` has room for this map's features and scratch values.
  bool fits(const SparseFeatures& out) const noexcept;
  // A state's window position and kernel values (in the buffers' scratch_w): its first
  // feature's index and the normaliser of its products.
  struct Kernels {
    std::size_t base;
    float norm;
  };
  // compute() and compute_q() for buffers that fit (decide's workspace was made for this layout).
  DecideStatus compute_fitting(std::span<const double> state, SparseFeatures& out) const noexcept;
  DecideStatus compute_q_fitting(std::span<const double> state, SparseFeatures& out, const float* weights,
                                 std::size_t row_stride, float* q) const noexcept;
  // The status of a state that compute() refuses: its first flawed value, in the state's order.
  DecideStatus first_flaw(std::span<const double> state) const noexcept;
  // compute() for NC continuous dimensions with windows of W cores (its loops unrolled), or
  // for any layout (W = NC = 0).
  // (Always inlined: else GCC does not inline them into the AVX2 clones.)
  template <std::size_t W, std::size_t NC>
  __attribute__((always_inline)) DecideStatus compute_with(std::span<const double> state, SparseFeatures& out) const noexcept;
  // compute_q() for three windows of 3 cores and W actions (a multiple of 8, at most 64).
  template <std::size_t W>
  __attribute__((always_inline)) DecideStatus compute_q_with(std::span<const double> state, SparseFeatures& out,
                                                             const float* weights, float* q) const noexcept;
  // What compute_with and compute_q_with share: the state checked, its windows and their
  // kernel values.
  template <std::size_t W, std::size_t NC>
  __attribute__((always_inline)) DecideStatus kernels_with(std::span<const double> state, SparseFeatures& out,
                                                           Kernels& k) const noexcept;
  // The features' indices from the window's first one.
  template <std::size_t W, std::size_t NC>
  __attribute__((always_inline)) void write_indices(std::size_t base, SparseFeatures& out) const noexcept;

  std::vector<double> discrete_count_;  // per state dimension: its value count, 0 if continuous
  std::vector<Window> windows_;         // the continuous dimensions, in the state's order
  std::vector<Indicator> indicators_;   // the discrete dimensions, in the state's order
  fsrl_basis_shape shape_;
  double radius_;
  bool finite_radius_;
  double guess_shift_;  // kernels_with's guess of a window's first core is pos + guess_shift_
  bool normalised_;
  std::size_t num_features_ = 1;
  std::size_t window_features_ = 1;
  std::size_t scratch_size_ = 0;
  bool three_windows_of_3_ = false;  // compute_with<3, 3> fits the layout
  std::vector<std::uint32_t> pattern_;  // feature offsets within the window product
  std::shared_ptr<const BasisPlugin> plugin_;
};

}  // namespace fsrl
