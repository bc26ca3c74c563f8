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

/// Immutable once built; compute() is thread-safe on a shared FeatureMap with per-thread
/// SparseFeatures.
class FSRL_API FeatureMap {
 public:
  /// @throws Error if the basis does not fit (see BasisPlugin::validate_shape).
  FeatureMap(std::vector<StateDim> state, const BasisSpec& basis,
             std::shared_ptr<const BasisPlugin> plugin);

  std::size_t num_dims() const { return dims_.size(); }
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
  /// [min, max] are clamped to the range. Real-time safe: no allocation, no lock, no exception.
  DecideStatus compute(std::span<const double> state, SparseFeatures& out) const noexcept;

 private:
  struct Dim {
    bool continuous;
    double min, max, inv_spacing;
    std::int32_t count;
    std::size_t stride;  // index stride of this dimension
    std::size_t window;  // cores a state can activate (1 for a discrete dimension)
    std::size_t offset;  // offset into the scratch buffers (continuous dimensions)
  };
  // compute() for NC continuous dimensions with windows of W cores (its loops unrolled), or
  // for any layout (W = NC = 0).
  template <std::size_t W, std::size_t NC>
  DecideStatus compute_with(std::span<const double> state, SparseFeatures& out) const noexcept;

  std::vector<Dim> dims_;
  fsrl_basis_shape shape_;
  double radius_;
  bool finite_radius_;
  bool normalised_;
  std::size_t num_features_ = 1;
  std::size_t window_features_ = 1;
  std::size_t scratch_size_ = 0;
  bool three_windows_of_3_ = false;  // compute_with<3, 3> fits the layout
  std::vector<std::uint32_t> pattern_;  // feature offsets within the window product
  std::shared_ptr<const BasisPlugin> plugin_;
};

}  // namespace fsrl
