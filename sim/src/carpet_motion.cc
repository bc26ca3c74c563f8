#include "fsrl/sim/carpet_motion.h"

#include <algorithm>

namespace fsrl::sim {

std::optional<CarpetMotion> CarpetMotion::plan(const Ball& b, double speed, double spin) {
  CarpetMotion m;
  const double g = b.gravity, r = b.radius, f = b.inertia_factor;
  double t = 0, s = 0, v = speed, w = spin;
  // Sliding: at most two pieces (a backspin first decays to zero, then the spin builds up until
  // the contact point sticks).
  for (int k = 0; k < 2; ++k) {
    const double sigma = v - r * w;
    if (sigma == 0) break;
    const double sg = sigma > 0 ? 1.0 : -1.0;
    const double sw = (w > 0 || (w == 0 && sg > 0)) ? 1.0 : -1.0;
    const double accel = -b.friction * g * sg;
    const double spin_rate = (b.friction * g * sg - b.rolling_resistance * g * sw) / (f * r);
    double dt = -sigma / (accel - r * spin_rate);
    const bool spin_reverses = w * spin_rate < 0 && -w / spin_rate < dt;
    if (spin_reverses) dt = -w / spin_rate;
    if (accel < 0 && v <= -accel * dt) return std::nullopt;  // halts while sliding
    m.pieces_[m.count_++] = {t, s, v, accel, w, spin_rate};
    t += dt;
    s += v * dt + 0.5 * accel * dt * dt;
    v += accel * dt;
    w = spin_reverses ? 0.0 : v / r;
    if (!spin_reverses) break;
  }
  const double accel = -b.rolling_resistance * g / (1.0 + f);
  m.pieces_[m.count_++] = {t, s, v, accel, w, accel / r};
  m.stop_ = t + v / -accel;
  for (int i = 0; i < m.count_; ++i) m.top_speed_ = std::max(m.top_speed_, m.pieces_[i].speed);
  return m;
}

CarpetMotion::Point CarpetMotion::at(double t) const {
  const bool stopped = t >= stop_;
  if (stopped) t = stop_;
  int i = count_ - 1;
  while (i > 0 && pieces_[i].t > t) --i;
  const Piece& p = pieces_[i];
  const double dt = t - p.t;
  Point out{p.distance + p.speed * dt + 0.5 * p.accel * dt * dt, p.speed + p.accel * dt,
            p.spin + p.spin_rate * dt};
  if (stopped) out.speed = out.spin = 0;
  return out;
}

double CarpetMotion::time_to_speed(double speed) const {
  for (int i = 0; i < count_; ++i) {
    const Piece& p = pieces_[i];
    if (p.speed <= speed) return p.t;
    const double end = i + 1 < count_ ? pieces_[i + 1].t : stop_;
    if (p.accel < 0 && p.speed + p.accel * (end - p.t) <= speed) {
      return p.t + (p.speed - speed) / -p.accel;
    }
  }
  return stop_;
}

}  // namespace fsrl::sim
