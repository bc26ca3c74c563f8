/* Gaussian truncated at 3 sigma: exp(-x^2 / (2 sigma^2)) for |x| < 3 sigma, else 0. */
#include <math.h>

#include "fsrl/basis_plugin_define.h"

static double radius(const fsrl_basis_shape* s) { return 3.0 * s->sigma; }

static double kernel(const fsrl_basis_shape* s, double x) {
  if (fabs(x) >= 3.0 * s->sigma) return 0.0;
  return exp(x * x * (-0.5 / (s->sigma * s->sigma)));
}

FSRL_DEFINE_BASIS_PLUGIN("gaussian3sigma", "1.0.0", radius, kernel)
