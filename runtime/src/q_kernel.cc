// The Q-value kernel: the sparse accumulation of every agent's Q-values over the active rows of
// a fused weight matrix, and the greedy action. Built with -ffp-contract=off (runtime/CMakeLists.txt)
// so that its AVX2 and default clones give the same bits.
#include "fsrl/q_kernel.h"

#include <cstdint>

#include "simd_clones.h"

namespace fsrl {

namespace {

// Eight floats as one value (GCC/Clang vector extension): an AVX register in the AVX2 clone,
// two SSE registers in the default one.
typedef float Float8 __attribute__((vector_size(32)));
// The same, at any float's address and allowed to alias floats: for storing into q.
typedef float UnalignedFloat8 __attribute__((vector_size(32), aligned(4), may_alias));

// acc += v * p[0..8). Vectors pass by reference only: a 32-byte vector by value would change
// the calling convention between the AVX2 and the default clone.
inline void add_scaled8(Float8& acc, const Float8& v, const float* p) noexcept {
  Float8 w;
  __builtin_memcpy(&w, p, sizeof w);
  acc += v * w;
}

// One tile of W actions: W / 8 independent accumulators stay in registers and each row chunk is
// read once. Per action the sum runs feature after feature, exactly as a plain loop would; the
// many independent accumulators hide the latency of the additions.
template <std::size_t W>
inline void accumulate_tile(const std::uint32_t* index, const float* value, std::size_t count,
                            const float* weights, std::size_t row_stride, float* q) noexcept {
  constexpr std::size_t kVectors = W / 8;
  auto row = [&](std::size_t f) { return weights + static_cast<std::size_t>(index[f]) * row_stride; };
  // The first feature's products added to zeros (count >= 1: accumulate_q takes 0 apart), as
  // the loop adds every later one. Peeled so: with zeros before one loop over all features GCC
  // 12 keeps the accumulators in memory (806 instructions instead of 568 for 27 x 48).
  Float8 acc[kVectors];
  {
    const Float8 v = {value[0], value[0], value[0], value[0], value[0], value[0], value[0], value[0]};
    const float* r = row(0);
    for (std::size_t j = 0; j < kVectors; ++j) {
      acc[j] = Float8{};
      add_scaled8(acc[j], v, r + 8 * j);
    }
  }
  for (std::size_t f = 1; f < count; ++f) {
    const float x = value[f];
    const Float8 v = {x, x, x, x, x, x, x, x};
    const float* r = row(f);
    for (std::size_t j = 0; j < kVectors; ++j) add_scaled8(acc[j], v, r + 8 * j);
  }
  // Straight from the registers (a copy of the array would go through the stack).
  for (std::size_t j = 0; j < kVectors; ++j) *reinterpret_cast<UnalignedFloat8*>(q + 8 * j) = acc[j];
}

}  // namespace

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
    case 16: return accumulate_tile<16>(index, value, count, weights, row_stride, q);
    case 32: return accumulate_tile<32>(index, value, count, weights, row_stride, q);
    case 48: return accumulate_tile<48>(index, value, count, weights, row_stride, q);
    case 64: return accumulate_tile<64>(index, value, count, weights, row_stride, q);
    default: break;
  }
  // Wide rows (C-RL): stream each active row whole into q, which stays in L1; sequential rows
  // are what the hardware prefetcher serves best.
  for (std::size_t a = 0; a < row_stride; a += 8) __builtin_memset(q + a, 0, 8 * sizeof(float));
  for (std::size_t f = 0; f < count; ++f) {
    const Float8 v = Float8{} + value[f];
    const float* row = weights + static_cast<std::size_t>(index[f]) * row_stride;
    for (std::size_t a = 0; a < row_stride; a += 8) {
      Float8 acc;
      __builtin_memcpy(&acc, q + a, sizeof acc);
      add_scaled8(acc, v, row + a);
      __builtin_memcpy(q + a, &acc, sizeof acc);
    }
  }
}

namespace {
typedef float Float4 __attribute__((vector_size(16)));
}  // namespace

// Lowest index among the maxima. The maximum is found four lanes at a time (exact: Q-values
// are finite), then its first occurrence; the answer equals a sequential scan's.
std::size_t greedy_action(const float* q, std::size_t n) noexcept {
  float best = q[0];
  std::size_t a = 0;
  if (n >= 4) {
    Float4 m;
    __builtin_memcpy(&m, q, sizeof m);
    for (a = 4; a + 4 <= n; a += 4) {
      Float4 v;
      __builtin_memcpy(&v, q + a, sizeof v);
      m = v > m ? v : m;
    }
    const float m01 = m[0] > m[1] ? m[0] : m[1];
    const float m23 = m[2] > m[3] ? m[2] : m[3];
    best = m01 > m23 ? m01 : m23;
  }
  for (; a < n; ++a) best = q[a] > best ? q[a] : best;
  std::size_t i = 0;
  while (q[i] != best) ++i;
  return i;
}

}  // namespace fsrl
