/* Full-support Gaussian RBF, the classical baseline: k(x) = exp(-x^2 / (2 sigma^2)). */
#include <math.h>

#include "fsrl/basis_plugin_define.h"

static double radius(const fsrl_basis_shape* shape) {
  (void)shape;
  return INFINITY;
}

static double kernel(const fsrl_basis_shape* s, double x) {
  return exp(x * x * (-0.5 / (s->sigma * s->sigma)));
}

FSRL_DEFINE_BASIS_PLUGIN("gaussian", "1.0.0", radius, kernel)
