#pragma once
/// @file
/// The closed-form motion of a ball on the carpet after a kick: Coulomb sliding until the
/// contact point sticks, then rolling without slip against rolling resistance until it stops.
/// The world's fast path uses it instead of integrating a ball that no foot can reach.
///
/// The ball moves along a fixed horizontal line; its horizontal spin is about the horizontal
/// axis perpendicular to that line (no spin about the line of travel, which would turn the
/// slip sideways); spin about the vertical has no effect (there is no torsional friction).
/// Then, with slip sigma = v - r w (v the speed along the line, w the spin, positive when
/// rolling forward), dynamic friction mu and rolling-resistance coefficient mu_r, each piece has
/// constant rates:
///
///     dv/dt = -mu g sgn(sigma)
///     dw/dt = (mu g sgn(sigma) - mu_r g sgn(w)) / (f r)        (I = f m r^2)
///     rolling (sigma = 0): dv/dt = r dw/dt = -mu_r g / (1 + f)
///
/// The normal force is the ball's weight: a ball ringing on the carpet presses with its weight
/// on average, and sliding friction, proportional to it, does too. A pure slide ends at the
/// rolling speed v0 / (1 + f), 5/7 of the kick speed for a solid sphere.
///
/// Thread safety: a value type; const member functions may be called concurrently.

#include <array>
#include <optional>

namespace fsrl::sim {

class CarpetMotion {
 public:
  struct Ball {
    double radius = 0;
    double inertia_factor = 0;      ///< f in I = f m r^2
    double friction = 0;            ///< dynamic (sliding) friction coefficient, mu
    double rolling_resistance = 0;  ///< mu_r: torque mu_r r F_n against rolling
    double gravity = 9.81;
  };
  struct Point {
    double distance = 0;  ///< travelled along the line since the start [m]
    double speed = 0;     ///< along the line [m/s]
    double spin = 0;      ///< about the axis z x direction [rad/s]
  };

  /// The motion from `speed` (>= 0) and `spin`. std::nullopt where the closed form does not
  /// cover it: the ball would come to a halt while still sliding (a strong backspin), after
  /// which it would reverse.
  static std::optional<CarpetMotion> plan(const Ball& ball, double speed, double spin);

  /// The state `t` seconds after the start (t >= 0); at rest after stop_time().
  Point at(double t) const;
  /// When it stops.
  double stop_time() const { return stop_; }
  /// Its highest speed (a ball with topspin speeds up while it slides).
  double top_speed() const { return top_speed_; }
  /// The first time its speed is at most `speed` (0 if it already is at the start).
  double time_to_speed(double speed) const;

 private:
  struct Piece {
    double t = 0, distance = 0, speed = 0, accel = 0, spin = 0, spin_rate = 0;
  };
  std::array<Piece, 3> pieces_{};  // at most two sliding pieces and the roll
  int count_ = 0;
  double stop_ = 0, top_speed_ = 0;
};

}  // namespace fsrl::sim
