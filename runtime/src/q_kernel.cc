// The Q-value kernel: the sparse accumulation of every agent's Q-values over the active rows of
// a fused weight matrix, and the greedy action. Built with -ffp-contract=off (runtime/CMakeLists.txt)
// so that its AVX2 and default clones give the same bits.
#include "fsrl/q_kernel.h"

#include <cstdint>

#include "q_kernel_inline.h"
#include "simd_clones.h"

namespace fsrl {

using detail::add_scaled8;
using detail::broadcast8;
using detail::Float8;

// An AVX2 clone on x86-64 (simd_clones.h).
FSRL_SIMD_CLONES void accumulate_q(
    const SparseFeatures& features, const float* weights, std::size_t row_stride,
    float* q) noexcept {
  const std::uint32_t* index = features.index.data();
  const float* value = features.value.data();
  const std::size_t count = features.count;
  if (count == 0) {
    for (std::size_t a = 0; a < row_stride; a += 8) __builtin_memset(q + a, 0, 8 * sizeof(float));
    return;
  }
  switch (row_stride) {
    case 16: return detail::accumulate_tile<16>(index, value, count, weights, row_stride, q);
    case 32: return detail::accumulate_tile<32>(index, value, count, weights, row_stride, q);
    case 48: return detail::accumulate_tile<48>(index, value, count, weights, row_stride, q);
    case 64: return detail::accumulate_tile<64>(index, value, count, weights, row_stride, q);
    default: break;
  }
  // Wide rows (C-RL): stream each active row whole into q, which stays in L1; sequential rows
  // are what the hardware prefetcher serves best.
  for (std::size_t a = 0; a < row_stride; a += 8) __builtin_memset(q + a, 0, 8 * sizeof(float));
  for (std::size_t f = 0; f < count; ++f) {
    Float8 v;
    broadcast8(v, value[f]);
    const float* row = weights + static_cast<std::size_t>(index[f]) * row_stride;
    for (std::size_t a = 0; a < row_stride; a += 8) {
      Float8 acc;
      __builtin_memcpy(&acc, q + a, sizeof acc);
      add_scaled8(acc, v, row + a);
      __builtin_memcpy(q + a, &acc, sizeof acc);
    }
  }
}

std::size_t greedy_action(const float* q, std::size_t n) noexcept { return detail::greedy_index(q, n); }

}  // namespace fsrl
