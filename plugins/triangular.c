/* Triangular kernel: 1 - |x| / r for |x| < r = width / 2. */
#include <math.h>

#include "fsrl/basis_plugin_define.h"

static double radius(const fsrl_basis_shape* s) { return 0.5 * s->width; }

static double kernel(const fsrl_basis_shape* s, double x) {
  const double u = fabs(x) * (2.0 / s->width);
  return u >= 1.0 ? 0.0 : 1.0 - u;
}

FSRL_DEFINE_BASIS_PLUGIN("triangular", "1.0.0", radius, kernel)
