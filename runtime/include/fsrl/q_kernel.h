#pragma once
/// @file
/// The one Q-value kernel, shared by the runtime's decide() and the trainer's learner: sparse
/// features times a fused weight matrix, and the greedy action. Both are real-time safe (no
/// allocation, no lock) and give the same bits on every CPU the runtime dispatches to (the AVX2
/// and default clones are built without floating-point contraction).

#include <cstddef>

#include "fsrl/export.h"
#include "fsrl/feature_map.h"

namespace fsrl {

/// Row stride granularity of weight matrices passed to accumulate_q, in floats (64 bytes).
inline constexpr std::size_t kRowAlign = 16;

/// q[a] = sum over active features f of value[f] * weights[index[f] * row_stride + a], for every
/// a < row_stride: the one Q-value kernel, shared by the runtime and the trainer. `row_stride`
/// must be a multiple of kRowAlign (pad the actions with zero weights); q must hold row_stride
/// floats. Per action the sum runs in feature order, from 0 plus the first feature's product.
/// FeatureMap::compute_q gives the same bits with the features in one pass (what decide() and
/// the learner call). Real-time safe.
FSRL_API void accumulate_q(const SparseFeatures& features, const float* weights, std::size_t row_stride,
                  float* q) noexcept;

/// The greedy action of `n` >= 1 finite Q-values: the lowest index among equal maxima (what
/// decide() picks; the trainer's greedy choice is the same function). Real-time safe.
FSRL_API std::size_t greedy_action(const float* q, std::size_t n) noexcept;

}  // namespace fsrl
