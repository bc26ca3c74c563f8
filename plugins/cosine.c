/* Cosine kernel scaled to 1 at its centre: cos(pi x / (2 r)) for |x| < r = width / 2. */
#include <math.h>

#include "fsrl/basis_plugin_define.h"

static const double kPi = 3.14159265358979323846; /* M_PI is not in strict C11 */

static double radius(const fsrl_basis_shape* s) { return 0.5 * s->width; }

static double kernel(const fsrl_basis_shape* s, double x) {
  const double u = x * (2.0 / s->width);
  return fabs(u) >= 1.0 ? 0.0 : cos(0.5 * kPi * u);
}

FSRL_DEFINE_BASIS_PLUGIN("cosine", "1.0.0", radius, kernel)
