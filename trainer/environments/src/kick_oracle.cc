// The kick's oracle: a scripted approach-and-kick controller that reads the world.
#include "fsrl/environments/kick_oracle.h"

#include <algorithm>
#include <cmath>

#include "fsrl/error.h"

namespace fsrl::trainer {
namespace {

double wrap(double a) { return std::remainder(a, 2 * M_PI); }

// The search: both feet, four lateral offsets, six stand-offs.
constexpr int kFeet[] = {+1, -1};
constexpr double kOffsets[] = {0.03, 0.04, 0.05, 0.06};
constexpr double kStandoffs[] = {0.3, 0.4, 0.5, 0.6, 0.7, 0.8};

// Gains per second: a command is held for one decision (a half-step), so an error of e asks
// for e times the gain.
constexpr double kPositionGain = 1.5, kHeadingGain = 2.0, kLineGain = 2.0;

}  // namespace

bool kick_oracle_candidate(int index, KickOracleParams& p) {
  constexpr int offsets = std::size(kOffsets), standoffs = std::size(kStandoffs);
  if (index < 0 || index >= static_cast<int>(std::size(kFeet)) * offsets * standoffs) return false;
  p = {};
  p.foot = kFeet[index / (offsets * standoffs)];
  p.offset = kOffsets[(index / standoffs) % offsets];
  p.standoff = kStandoffs[index % standoffs];
  return true;
}

KickOracle::KickOracle(const KickEnvironment& env, const KickOracleParams& params,
                       std::vector<CommandRange> ranges)
    : env_(env), p_(params), ranges_(std::move(ranges)) {
  if (ranges_.size() != 3) throw Error("the kick oracle needs the ranges of vx, vy and vtheta");
}

void KickOracle::begin(std::span<const double>, std::span<double> command) {
  kicking_ = false;
  decide(command);
}

void KickOracle::next(std::span<const double>, std::span<const double>, Ending ending,
                      std::span<double> command) {
  if (ending == Ending::kNone) decide(command);
}

void KickOracle::decide(std::span<double> command) {
  const sim::Observation& o = env_.observation();
  const double px = o.robot.x, py = o.robot.y, th = o.robot.theta;
  // The ball-to-target line: u along it, n to its left.
  double ux = o.target_x - o.ball.x, uy = o.target_y - o.ball.y;
  const double len = std::hypot(ux, uy);
  ux /= len, uy /= len;
  const double nx = -uy, ny = ux;
  const double heading = std::atan2(uy, ux);
  // The robot's centre passes the ball on the line shifted so that the kicking foot is on it
  // (the left foot is to the robot's left: the centre is to the line's right).
  const double lx = o.ball.x - p_.foot * p_.offset * nx, ly = o.ball.y - p_.foot * p_.offset * ny;
  const double along = (px - lx) * ux + (py - ly) * uy;  // negative: behind the ball
  const double across = (px - lx) * nx + (py - ly) * ny;
  double goal_x = lx - p_.standoff * ux, goal_y = ly - p_.standoff * uy;
  if (!kicking_ && along > -p_.standoff * 0.6) {
    // Beside or ahead of the ball: round it on the side the robot is on, well clear.
    const double side = across >= 0 ? 1.0 : -1.0;
    goal_x += side * 0.35 * nx;
    goal_y += side * 0.35 * ny;
  }
  const double ex = goal_x - px, ey = goal_y - py;
  const double dist = std::hypot(ex, ey);
  if (!kicking_ && dist < 0.02 && std::abs(wrap(heading - th)) < 4 * M_PI / 180 &&
      along < -p_.standoff * 0.6) {
    kicking_ = true;
  }
  double vx, vy, vt;
  const double c = std::cos(th), s = std::sin(th);
  if (kicking_) {
    vx = p_.kick_speed;
    const double lateral = across;  // in the robot's frame the line's left is its left
    vy = -kLineGain * lateral;
    vt = kHeadingGain * wrap(heading - th);
  } else {
    // Far: face the way to go (walking forward is fastest); near: face the target.
    const double face = dist > 0.25 ? std::atan2(ey, ex) : heading;
    vt = kHeadingGain * wrap(face - th);
    vx = kPositionGain * (c * ex + s * ey);
    vy = kPositionGain * (-s * ex + c * ey);
    if (std::abs(wrap(face - th)) > M_PI / 4) vx = std::min(vx, 0.0);  // turn first
  }
  const double v[3] = {vx, vy, vt};
  for (int i = 0; i < 3; ++i) command[static_cast<std::size_t>(i)] = std::clamp(v[i], ranges_[static_cast<std::size_t>(i)].min, ranges_[static_cast<std::size_t>(i)].max);
}

std::unique_ptr<Chooser> KickEnvironment::candidate(int index, const std::vector<CommandRange>& ranges) const {
  KickOracleParams p;
  if (!kick_oracle_candidate(index, p)) return nullptr;
  return std::make_unique<KickOracle>(*this, p, ranges);
}

}  // namespace fsrl::trainer
