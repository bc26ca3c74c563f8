/* Box kernel of one cell, the tabular representation: 1 for |x| <= 1/2, else 0, in centre
 * spacings (width and sigma are not used). Each state activates the core nearest to it, so a
 * normalised basis of box kernels is a table over the grid of centres (the authors' dribbling
 * prototype maps a state to its nearest node). Half way between two centres (within 1e-9 of a
 * spacing, so that rounding decides nothing) both are 1, each 1/2 once normalised; the support
 * radius is just beyond that. */
#include <math.h>

#include "fsrl/basis_plugin_define.h"

static const double kHalf = 0.5 + 1e-9;

static double radius(const fsrl_basis_shape* s) {
  (void)s;
  return kHalf + 1e-9;
}

static double kernel(const fsrl_basis_shape* s, double x) {
  (void)s;
  return fabs(x) < kHalf ? 1.0 : 0.0;
}

FSRL_DEFINE_BASIS_PLUGIN("box", "1.0.0", radius, kernel)
