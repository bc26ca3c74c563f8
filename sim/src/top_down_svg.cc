#include "fsrl/sim/top_down_svg.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

namespace fsrl::sim {
namespace {

constexpr double kScale = 400.0;  // pixels per metre
constexpr double kMargin = 0.3;   // metres around the action

struct View {
  double x0, y0, x1, y1;
  // World x (towards the goal at x = 0) is drawn leftwards... keep x to the right, y up.
  double px(double x) const { return (x - x0) * kScale; }
  double py(double y) const { return (y1 - y) * kScale; }
};

std::string num(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.1f", v);
  return b;
}

void footprint(std::ostringstream& out, const View& v, const Pose2& p, const char* colour) {
  const double deg = -p.theta * 180.0 / M_PI;  // SVG y points down
  out << "<rect x='" << num(v.px(p.x) - 0.075 * kScale) << "' y='" << num(v.py(p.y) - 0.0375 * kScale)
      << "' width='" << num(0.15 * kScale) << "' height='" << num(0.075 * kScale)
      << "' fill='none' stroke='" << colour << "' stroke-width='1.5' transform='rotate(" << num(deg)
      << " " << num(v.px(p.x)) << " " << num(v.py(p.y)) << ")'/>\n";
}

}  // namespace

std::string top_down_svg(const EpisodeTrace& t) {
  View v{1e9, 1e9, -1e9, -1e9};
  auto grow = [&](double x, double y) {
    v.x0 = std::min(v.x0, x); v.y0 = std::min(v.y0, y);
    v.x1 = std::max(v.x1, x); v.y1 = std::max(v.y1, y);
  };
  grow(0.0, -t.goal_width / 2 - 0.1);
  grow(0.0, t.goal_width / 2 + 0.1);
  for (const Observation& o : t.samples) {
    grow(o.robot.x, o.robot.y);
    grow(o.ball.x, o.ball.y);
  }
  v.x0 -= kMargin; v.y0 -= kMargin; v.x1 += kMargin; v.y1 += kMargin;
  std::ostringstream out;
  const double w = (v.x1 - v.x0) * kScale, h = (v.y1 - v.y0) * kScale;
  out << "<svg xmlns='http://www.w3.org/2000/svg' width='" << num(w) << "' height='" << num(h + 30)
      << "'>\n<rect width='100%' height='100%' fill='#2e7d32'/>\n";
  // Field lines: the goal line (x = 0), the side lines, the penalty mark at 1.3 m.
  out << "<line x1='" << num(v.px(0)) << "' y1='0' x2='" << num(v.px(0)) << "' y2='" << num(h)
      << "' stroke='white' stroke-width='3'/>\n";
  for (const double y : {-t.field.width / 2, t.field.width / 2}) {
    out << "<line x1='0' y1='" << num(v.py(y)) << "' x2='" << num(w) << "' y2='" << num(v.py(y))
        << "' stroke='white' stroke-width='3'/>\n";
  }
  out << "<circle cx='" << num(v.px(1.3)) << "' cy='" << num(v.py(0)) << "' r='4' fill='white'/>\n";
  // Goal: posts and net behind the line.
  out << "<rect x='" << num(v.px(-0.5)) << "' y='" << num(v.py(t.goal_width / 2)) << "' width='"
      << num(0.5 * kScale) << "' height='" << num(t.goal_width * kScale)
      << "' fill='#cccccc' fill-opacity='0.4' stroke='white'/>\n";
  for (const double y : {-t.goal_width / 2 - 0.05, t.goal_width / 2 + 0.05}) {
    out << "<circle cx='" << num(v.px(0)) << "' cy='" << num(v.py(y)) << "' r='" << num(0.05 * kScale)
        << "' fill='white'/>\n";
  }
  // Robot path and footprints (a foot is drawn where it stood still).
  out << "<polyline fill='none' stroke='#1565c0' stroke-width='2' points='";
  for (const Observation& o : t.samples) out << num(v.px(o.robot.x)) << "," << num(v.py(o.robot.y)) << " ";
  out << "'/>\n";
  for (std::size_t i = 1; i < t.samples.size(); ++i) {
    const Observation &a = t.samples[i - 1], &b = t.samples[i];
    if (b.phase_time < a.phase_time) {  // a new phase: both feet are on the ground
      footprint(out, v, b.left_foot, "#ffeb3b");
      footprint(out, v, b.right_foot, "#ff9800");
    }
  }
  // Ball path and rest position.
  out << "<polyline fill='none' stroke='white' stroke-dasharray='6,4' stroke-width='2' points='";
  for (const Observation& o : t.samples) out << num(v.px(o.ball.x)) << "," << num(v.py(o.ball.y)) << " ";
  out << "'/>\n";
  if (!t.samples.empty()) {
    const Observation& first = t.samples.front();
    const Observation& last = t.samples.back();
    out << "<circle cx='" << num(v.px(first.ball.x)) << "' cy='" << num(v.py(first.ball.y)) << "' r='"
        << num(0.05 * kScale) << "' fill='none' stroke='white' stroke-dasharray='3,3'/>\n";
    out << "<circle cx='" << num(v.px(last.ball.x)) << "' cy='" << num(v.py(last.ball.y)) << "' r='"
        << num(0.05 * kScale) << "' fill='white' stroke='black'/>\n";
  }
  out << "<text x='8' y='" << num(h + 20) << "' font-family='sans-serif' font-size='14' fill='white'>"
      << t.title << " (yellow: left foot, orange: right foot, dashed: ball path)</text>\n</svg>\n";
  return out.str();
}

}  // namespace fsrl::sim
