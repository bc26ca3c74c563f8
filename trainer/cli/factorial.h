#pragma once
// figure5-factorial: Figure 5's kernels crossed with the basis settings the paper does not give
// (issue 39): support radius (in grid spacings), whether Q is normalised by the sum of the
// features, and what the traces add (the features as Q sees them, or before normalising: the
// authors' MATLAB mix), optionally over a grid of step sizes. Each cell is one condition of an
// experiment (its own resumable training folder); this file names the cells, turns each into
// scenario overrides, and writes the factorial's tables and heat map from their curves and
// held-out evaluations.

#include <array>
#include <string>
#include <vector>

#include "fsrl/run/curves.h"

namespace fsrl::trainer::cli {

struct FactorialCell {
  std::string kernel;
  /// Support radius in grid spacings: width = 2 r for the polynomial kernels, sigma = r / 3 for
  /// both Gaussians (the 3-sigma one's support; the Gaussian RBF is not truncated).
  double radius = 1.5;
  /// "normalised" (Q and traces), "traces-unnormalised" (Q normalised, traces not: the authors'
  /// MATLAB), "unnormalised" (neither).
  std::string normalisation;
  double alpha = 0;  ///< the step size; 0: the scenario's

  std::string slug() const;
  /// The --set overrides that make a scenario this cell.
  std::vector<std::string> overrides() const;
};

/// 5 kernels x radii {1, 1.5, 2} x the 3 normalisations x step sizes: the scenario's (alpha 0)
/// and each of `alphas`.
std::vector<FactorialCell> factorial_cells(const std::vector<double>& alphas);

/// One cell's results: its training curves and its trials' held-out metrics
/// (goal rate, DistanceError, AngleError, one row per trial); or why its learning diverged.
struct CellResult {
  FactorialCell cell;
  Curves curves;
  std::vector<std::array<double, 3>> held_out;
  std::string diverged;  ///< the LearningDiverged message; empty: trained
};

/// Writes factorial.csv (every cell, every figure with its standard error), factorial.md (the
/// table at the scenario's step size and, with a grid, at each cell's best step size by its
/// training area; then every cell where cosine or Epanechnikov beats the Gaussian RBF beyond two
/// standard errors) and, through plot_factorial.py, factorial.png. Prints factorial.md.
void write_factorial(const std::string& out, const std::string& title, const std::vector<CellResult>& cells);

}  // namespace fsrl::trainer::cli
