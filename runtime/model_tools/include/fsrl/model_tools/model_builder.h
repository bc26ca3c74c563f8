#pragma once
/// @file
/// Building models without a trainer: the paper's layouts, random or zero weights, golden
/// examples. Used by `fsrl-runtime make-model`, the tests and the benchmarks.
///
/// Reproducibility: every random value comes from std::mt19937_64 seeded with the given seed
/// and converted to floating point with an explicit bit recipe, so the same seed gives the same
/// model on every platform.

#include <cstdint>
#include <string>

#include "fsrl/basis_plugin.h"
#include "fsrl/model.h"

namespace fsrl {

enum class Decomposition {
  kDecentralized,  ///< D-RL: one agent per action dimension (vx, vy, vtheta)
  kCentralized,    ///< C-RL: one agent over all 16 x 15 x 17 = 4080 joint actions
};

/// The paper's Table 1 layout: rho 0..800 mm (15 cores), gamma -70..70 deg (11), phi -90..90
/// deg (13), phaseType (2 values); vx 0..120 mm/s (16), vy -70..70 mm/s (15), vtheta -30..30
/// deg/s (17); Table 2's basis (sigma 0.5, width 3, normalised). Weights are zero; no golden
/// examples.
Model make_paper_model(Decomposition decomposition, const std::string& kernel);

/// Evenly spaced action values: count values from lo to hi inclusive.
std::vector<double> linspace(double lo, double hi, int count);

/// Sets every weight to a uniform random value in [-scale, scale).
void randomise_weights(Model& model, std::uint64_t seed, float scale);

/// Uniform random states over the model's state space (continuous dimensions from min to max,
/// discrete ones over their values), [count x dims], reproducible for a seed.
std::vector<double> random_states(const Model& model, std::size_t count, std::uint64_t seed);

/// Replaces the model's golden examples with `count` random states and the Q-values and
/// actions that `plugin` gives for them. @throws Error if the plugin does not fit the model.
void add_golden_examples(Model& model, std::shared_ptr<const BasisPlugin> plugin,
                         std::size_t count, std::uint64_t seed);

}  // namespace fsrl
