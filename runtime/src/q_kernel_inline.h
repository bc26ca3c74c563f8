#pragma once
// Internal to the runtime: the Q-value kernel's inline parts (fsrl/q_kernel.h). The register
// tiles serve accumulate_q (q_kernel.cc) and FeatureMap's one-pass features and Q-values
// (feature_map.cc): every tile sums each action's Q-value feature after feature in the
// features' order, the first feature's product added to zero, so all of them give the same
// bits (the runtime is built without floating-point contraction, runtime/CMakeLists.txt). The
// greedy action serves greedy_action and decide (policy.cc).

#include <cstddef>
#include <cstdint>

namespace fsrl::detail {

// Eight floats as one value (GCC/Clang vector extension): an AVX register in the AVX2 clone,
// two SSE registers in the default one.
typedef float Float8 __attribute__((vector_size(32)));
// The same, at any float's address and allowed to alias floats: for storing into q.
typedef float UnalignedFloat8 __attribute__((vector_size(32), aligned(4), may_alias));

// v = x in every lane (one vbroadcastss from memory with AVX2).
inline void broadcast8(Float8& v, float x) noexcept { v = Float8{x, x, x, x, x, x, x, x}; }

// acc += v * p[0..8). Vectors pass by reference only: a 32-byte vector by value would change
// the calling convention between the AVX2 and the default clone.
inline void add_scaled8(Float8& acc, const Float8& v, const float* p) noexcept {
  Float8 w;
  __builtin_memcpy(&w, p, sizeof w);
  acc += v * w;
}

// q[0 .. 8 K) from K accumulators, straight from the registers (a copy of the array would go
// through the stack).
template <std::size_t K>
inline void store8(const Float8 (&acc)[K], float* q) noexcept {
  for (std::size_t j = 0; j < K; ++j) *reinterpret_cast<UnalignedFloat8*>(q + 8 * j) = acc[j];
}

// One tile of W actions over `count` >= 1 listed features: W / 8 independent accumulators stay
// in registers and each row chunk is read once; the many independent accumulators hide the
// latency of the additions.
template <std::size_t W>
inline void accumulate_tile(const std::uint32_t* index, const float* value, std::size_t count,
                            const float* weights, std::size_t row_stride, float* q) noexcept {
  constexpr std::size_t kVectors = W / 8;
  auto row = [&](std::size_t f) { return weights + static_cast<std::size_t>(index[f]) * row_stride; };
  // The first feature's products added to zeros, as the loop adds every later one. Peeled so:
  // with zeros before one loop over all features GCC 12 keeps the accumulators in memory (806
  // instructions instead of 568 for 27 x 48).
  Float8 acc[kVectors];
  {
    Float8 v;
    broadcast8(v, value[0]);
    const float* r = row(0);
    for (std::size_t j = 0; j < kVectors; ++j) {
      acc[j] = Float8{};
      add_scaled8(acc[j], v, r + 8 * j);
    }
  }
  for (std::size_t f = 1; f < count; ++f) {
    Float8 v;
    broadcast8(v, value[f]);
    const float* r = row(f);
    for (std::size_t j = 0; j < kVectors; ++j) add_scaled8(acc[j], v, r + 8 * j);
  }
  store8(acc, q);
}

// The 27 features of three windows of 3 cores and their Q-values in one pass, for W actions:
// feature (a, b, c) has the value norm * k[a] * k[3 + b] * k[6 + c] (multiplied in that order,
// as FeatureMap's expansion does) and the row at `first_row` + a step[0] + b step[1] + c step[2];
// the values are written to value[9 a + 3 b + c], the features' order, in which they are summed.
template <std::size_t W>
inline void accumulate_windows_of_3(const float* k, float norm, const float* first_row,
                                    const std::size_t (&step)[3], float* value, float* q) noexcept {
  constexpr std::size_t kVectors = W / 8;
  Float8 acc[kVectors];
  for (std::size_t j = 0; j < kVectors; ++j) acc[j] = Float8{};
  // Each product is broadcast from where it was stored: GCC 12 builds a vector of a scalar in a
  // register lane by lane here (five instructions instead of one), so it must not know that
  // `stored` is `value` and forward the product.
  const float* stored = value;
  asm("" : "+r"(stored));
  // Unrolled whole: as loops, GCC 12 keeps the accumulators in memory.
#pragma GCC unroll 3
  for (std::size_t a = 0; a < 3; ++a) {
    const float va = norm * k[a];
#pragma GCC unroll 3
    for (std::size_t b = 0; b < 3; ++b) {
      const float vab = va * k[3 + b];
#pragma GCC unroll 3
      for (std::size_t c = 0; c < 3; ++c) {
        const std::size_t f = 9 * a + 3 * b + c;
        value[f] = vab * k[6 + c];
        Float8 v;
        broadcast8(v, stored[f]);
        const float* r = first_row + a * step[0] + b * step[1] + c * step[2];
        for (std::size_t j = 0; j < kVectors; ++j) add_scaled8(acc[j], v, r + 8 * j);
      }
    }
  }
  store8(acc, q);
}

typedef float Float4 __attribute__((vector_size(16)));

// Lowest index among the maxima. The maximum is found four lanes at a time (exact: Q-values
// are finite), then its first occurrence; the answer equals a sequential scan's.
inline std::size_t greedy_index(const float* q, std::size_t n) noexcept {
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

}  // namespace fsrl::detail
