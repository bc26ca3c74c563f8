#pragma once
// A value with its first and second derivatives along one parameter (time): forward-mode
// differentiation, so that prescribed motions computed by formulas (the legs' inverse
// kinematics) come with exact velocities and accelerations. Internal to fsrl_sim.

#include <array>
#include <cmath>

namespace fsrl::sim {

struct Jet {
  double v = 0, d = 0, dd = 0;  // value, d/dt, d2/dt2
};

inline Jet constant(double v) { return {v, 0, 0}; }
inline Jet operator+(const Jet& a, const Jet& b) { return {a.v + b.v, a.d + b.d, a.dd + b.dd}; }
inline Jet operator-(const Jet& a, const Jet& b) { return {a.v - b.v, a.d - b.d, a.dd - b.dd}; }
inline Jet operator-(const Jet& a) { return {-a.v, -a.d, -a.dd}; }
inline Jet operator*(const Jet& a, const Jet& b) {
  return {a.v * b.v, a.d * b.v + a.v * b.d, a.dd * b.v + 2 * a.d * b.d + a.v * b.dd};
}
inline Jet operator*(double k, const Jet& a) { return {k * a.v, k * a.d, k * a.dd}; }
inline Jet operator/(const Jet& a, const Jet& b) {
  const double q = a.v / b.v, qd = (a.d - q * b.d) / b.v;
  return {q, qd, (a.dd - 2 * qd * b.d - q * b.dd) / b.v};
}
inline Jet sqrt(const Jet& a) {
  const double s = std::sqrt(a.v), sd = a.d / (2 * s);
  return {s, sd, (a.dd - 2 * sd * sd) / (2 * s)};
}
inline Jet sin(const Jet& a) {
  const double s = std::sin(a.v), c = std::cos(a.v);
  return {s, c * a.d, c * a.dd - s * a.d * a.d};
}
inline Jet cos(const Jet& a) {
  const double s = std::sin(a.v), c = std::cos(a.v);
  return {c, -s * a.d, -s * a.dd - c * a.d * a.d};
}
inline Jet asin(const Jet& a) {
  const double k = 1 / std::sqrt(1 - a.v * a.v);
  return {std::asin(a.v), k * a.d, k * a.dd + a.v * k * k * k * a.d * a.d};
}
// atan2 with the value's branch chosen within pi of `near` (angles stay continuous).
inline Jet atan2(const Jet& y, const Jet& x, double near) {
  const double r2 = x.v * x.v + y.v * y.v;
  const double n = x.v * y.d - y.v * x.d;     // r2 * dtheta
  const double nd = x.v * y.dd - y.v * x.dd;  // d/dt of n
  const double r2d = 2 * (x.v * x.d + y.v * y.d);
  const double v = std::atan2(y.v, x.v);
  return {near + std::remainder(v - near, 2 * M_PI), n / r2, (nd * r2 - n * r2d) / (r2 * r2)};
}

using Vec3J = std::array<Jet, 3>;

inline Vec3J operator+(const Vec3J& a, const Vec3J& b) {
  return {a[0] + b[0], a[1] + b[1], a[2] + b[2]};
}
inline Vec3J operator-(const Vec3J& a, const Vec3J& b) {
  return {a[0] - b[0], a[1] - b[1], a[2] - b[2]};
}
inline Vec3J operator*(const Jet& k, const Vec3J& a) { return {k * a[0], k * a[1], k * a[2]}; }
inline Jet dot(const Vec3J& a, const Vec3J& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
inline Vec3J cross(const Vec3J& a, const Vec3J& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
inline Jet norm(const Vec3J& a) { return sqrt(dot(a, a)); }
inline Vec3J unit(const Vec3J& a) {
  const Jet n = norm(a);
  return {a[0] / n, a[1] / n, a[2] / n};
}

}  // namespace fsrl::sim
