#pragma once
/// @file
/// The trainer's random generator: std::mt19937_64 (its sequence is fixed by the C++ standard)
/// with explicit conversions to floating point, so a seed gives the same numbers on every
/// platform and build. Its state round-trips through text for checkpoints.
/// Thread safety: a plain value; one per trial.

#include <cstdint>
#include <random>
#include <string>

#include "fsrl/error.h"

namespace fsrl::trainer {

class Rng {
 public:
  explicit Rng(std::uint64_t seed) : engine_(seed) {}
  /// Uniform in [0, 1) from the top 53 bits.
  double uniform() { return static_cast<double>(engine_() >> 11) * 0x1.0p-53; }
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  /// 64 uniform bits.
  std::uint64_t bits() { return engine_(); }
  /// Uniform integer in [0, n), unbiased (rejection). Requires n >= 1.
  std::uint64_t below(std::uint64_t n);
  /// Standard normal (Box-Muller on two uniforms; no cached second value, so the state is the
  /// engine's alone).
  double normal();
  /// The engine's state as text, and back. @throws fsrl::Error for bad text.
  std::string save() const;
  void restore(const std::string& text);

 private:
  std::mt19937_64 engine_;
};

/// A well-mixed seed for stream `index` of a run seeded with `seed` (splitmix64), so trials and
/// their generators do not overlap.
std::uint64_t derive_seed(std::uint64_t seed, std::uint64_t index);

/// A seed as files store it (all 64 bits, decimal: "18446744073709551615"). @throws fsrl::Error
/// naming `where` for anything but 1 to 20 decimal digits that fit in 64 bits.
std::uint64_t seed_from_text(const std::string& text, const std::string& where);

}  // namespace fsrl::trainer
