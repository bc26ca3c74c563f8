#include "fsrl/sim/top_down_svg.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "fsrl/text.h"

namespace fsrl::sim {
namespace {

constexpr double kMargin = 0.3;   // metres around the action

// x to the right (the goal at x = 0 on the left), y up.
struct View {
  double x0, y0, x1, y1, scale;
  double px(double x) const { return (x - x0) * scale; }
  double py(double y) const { return (y1 - y) * scale; }
};

std::string num(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.1f", v);
  return b;
}

void footprint(std::ostringstream& out, const View& v, const Pose2& p, const char* colour) {
  const double deg = -p.theta * 180.0 / M_PI;  // SVG y points down
  out << "<rect x='" << num(v.px(p.x) - 0.075 * v.scale) << "' y='" << num(v.py(p.y) - 0.0375 * v.scale)
      << "' width='" << num(0.15 * v.scale) << "' height='" << num(0.075 * v.scale)
      << "' fill='none' stroke='" << colour << "' stroke-width='1.5' transform='rotate(" << num(deg)
      << " " << num(v.px(p.x)) << " " << num(v.py(p.y)) << ")'/>\n";
}

// Field lines near the goal: the goal line (x = 0), the side lines, the penalty mark at 1.3 m,
// the goal's posts and net; `h` and `w` the drawing's size in pixels.
void draw_field(std::ostringstream& out, const View& v, double h, double w, const FieldParams& field,
                double goal_width) {
  out << "<line x1='" << num(v.px(0)) << "' y1='0' x2='" << num(v.px(0)) << "' y2='" << num(h)
      << "' stroke='white' stroke-width='3'/>\n";
  for (const double y : {-field.width / 2, field.width / 2}) {
    out << "<line x1='0' y1='" << num(v.py(y)) << "' x2='" << num(w) << "' y2='" << num(v.py(y))
        << "' stroke='white' stroke-width='3'/>\n";
  }
  out << "<circle cx='" << num(v.px(1.3)) << "' cy='" << num(v.py(0)) << "' r='4' fill='white'/>\n";
  // Goal: posts and net behind the line.
  out << "<rect x='" << num(v.px(-0.5)) << "' y='" << num(v.py(goal_width / 2)) << "' width='"
      << num(0.5 * v.scale) << "' height='" << num(goal_width * v.scale)
      << "' fill='#cccccc' fill-opacity='0.4' stroke='white'/>\n";
  for (const double y : {-goal_width / 2 - 0.05, goal_width / 2 + 0.05}) {
    out << "<circle cx='" << num(v.px(0)) << "' cy='" << num(v.py(y)) << "' r='" << num(0.05 * v.scale)
        << "' fill='white'/>\n";
  }
}

}  // namespace

std::string top_down_svg(const EpisodeTrace& t) {
  View v{1e9, 1e9, -1e9, -1e9, t.scale};
  auto grow = [&](double x, double y) {
    v.x0 = std::min(v.x0, x); v.y0 = std::min(v.y0, y);
    v.x1 = std::max(v.x1, x); v.y1 = std::max(v.y1, y);
  };
  if (t.frame) {
    v.x0 = (*t.frame)[0], v.y0 = (*t.frame)[1], v.x1 = (*t.frame)[2], v.y1 = (*t.frame)[3];
  } else {
    grow(0.0, -t.goal_width / 2 - 0.1);
    grow(0.0, t.goal_width / 2 + 0.1);
    for (const Observation& o : t.samples) {
      grow(o.robot.x, o.robot.y);
      grow(o.ball.x, o.ball.y);
    }
    if (t.outcome) grow(t.outcome->rest_position.x, t.outcome->rest_position.y);
    v.x0 -= kMargin; v.y0 -= kMargin; v.x1 += kMargin; v.y1 += kMargin;
  }
  std::ostringstream out;
  const double w = (v.x1 - v.x0) * v.scale, h = (v.y1 - v.y0) * v.scale;
  const double text = t.legend ? 48 : 36;  // the caption strip
  out << "<svg xmlns='http://www.w3.org/2000/svg' width='" << num(w) << "' height='" << num(h + text)
      << "'>\n<rect width='100%' height='100%' fill='#2e7d32'/>\n";
  draw_field(out, v, h, w, t.field, t.goal_width);
  // Footprints (a foot is drawn where it stood still), then the robot's path above them.
  for (std::size_t i = 1; i < t.samples.size(); ++i) {
    const Observation &a = t.samples[i - 1], &b = t.samples[i];
    if (b.phase_time < a.phase_time) {  // a new phase: both feet are on the ground
      footprint(out, v, b.left_foot, "#ffeb3b");
      footprint(out, v, b.right_foot, "#ff9800");
    }
  }
  // A polyline's points as drawn: a point within half a pixel of the last one drawn adds nothing
  // (a resting ball, a robot standing still, the 5 ms samples of a slow walk), the last one is
  // always drawn.
  auto points = [&](const std::vector<std::pair<double, double>>& xy) {
    std::string s;
    double lx = 0, ly = 0;
    for (std::size_t i = 0; i < xy.size(); ++i) {
      const double x = v.px(xy[i].first), y = v.py(xy[i].second);
      const bool last = i + 1 == xy.size();
      if (!s.empty() && std::hypot(x - lx, y - ly) < 0.5 && !last) continue;
      const std::string p = num(x) + "," + num(y);
      if (last && s.size() >= p.size() && s.compare(s.size() - p.size(), p.size(), p) == 0) continue;
      s += (s.empty() ? "" : " ") + p;
      lx = x;
      ly = y;
    }
    return s;
  };
  std::vector<std::pair<double, double>> robot_path, ball_path;
  for (const Observation& o : t.samples) {
    robot_path.emplace_back(o.robot.x, o.robot.y);
    ball_path.emplace_back(o.ball.x, o.ball.y);
  }
  if (t.outcome) ball_path.emplace_back(t.outcome->rest_position.x, t.outcome->rest_position.y);
  // The highlighted stretches under the robot's path: its samples within each, as a wide band.
  for (const auto& [from, to] : t.highlighted) {
    std::vector<std::pair<double, double>> stretch;
    for (const Observation& o : t.samples) {
      if (o.time >= from - 1e-9 && o.time <= to + 1e-9) stretch.emplace_back(o.robot.x, o.robot.y);
    }
    if (stretch.size() < 2) continue;
    out << "<polyline fill='none' stroke='#e53935' stroke-opacity='0.55' stroke-width='"
        << num(std::max(9.0, 0.08 * v.scale)) << "' stroke-linecap='round' points='" << points(stretch) << "'/>\n";
  }
  out << "<polyline fill='none' stroke='#1565c0' stroke-width='3' points='" << points(robot_path) << "'/>\n";
  if (!t.samples.empty()) {  // the start pose: an arrow along the robot's heading
    const Pose2& r = t.samples.front().robot;
    const double c = std::cos(r.theta), s = std::sin(r.theta), L = 0.15, W = 0.06;
    out << "<polygon fill='#1565c0' stroke='white' points='" << num(v.px(r.x + L * c)) << ","
        << num(v.py(r.y + L * s)) << " " << num(v.px(r.x - W * s)) << "," << num(v.py(r.y + W * c))
        << " " << num(v.px(r.x + W * s)) << "," << num(v.py(r.y - W * c)) << "'/>\n";
  }
  // Ball path, through the touch, to where it came to rest.
  out << "<polyline fill='none' stroke='white' stroke-dasharray='6,4' stroke-width='2' points='"
      << points(ball_path) << "'/>\n";
  auto ball = [&](const Vec3d& at, const char* style) {
    out << "<circle cx='" << num(v.px(at.x)) << "' cy='" << num(v.py(at.y)) << "' r='"
        << num(0.05 * v.scale) << "' " << style << "/>\n";
  };
  if (!t.samples.empty()) ball(t.samples.front().ball, "fill='none' stroke='white' stroke-dasharray='3,3'");
  auto cross = [&](const Vec3d& p) {  // a touch
    const double d = 0.03 * v.scale;
    out << "<path d='M" << num(v.px(p.x) - d) << "," << num(v.py(p.y) - d) << " l" << num(2 * d) << ","
        << num(2 * d) << " m0," << num(-2 * d) << " l" << num(-2 * d) << "," << num(2 * d)
        << "' stroke='#e53935' stroke-width='3'/>\n";
  };
  for (const Vec3d& p : t.touches) cross(p);
  if (t.outcome) {
    cross(t.outcome->touch_position);
    ball(t.outcome->rest_position, "fill='white' stroke='black'");
  } else if (!t.samples.empty()) {
    ball(t.samples.back().ball, "fill='white' stroke='black'");
  }
  // Scale bar: half a metre, bottom right.
  const double bar = 0.5 * v.scale, bx = w - bar - 12, by = h - 14;
  out << "<line x1='" << num(bx) << "' y1='" << num(by) << "' x2='" << num(bx + bar) << "' y2='" << num(by)
      << "' stroke='white' stroke-width='4'/>\n<text x='" << num(bx + bar / 2) << "' y='" << num(by - 8)
      << "' font-family='sans-serif' font-size='13' fill='white' text-anchor='middle'>0.5 m</text>\n";
  out << "<rect y='" << num(h) << "' width='100%' height='" << num(text) << "' fill='#1b5e20'/>\n";
  const char* const big = t.legend ? "14" : "12";
  const char* const small = t.legend ? "13" : "12";
  out << "<text x='8' y='" << num(h + (t.legend ? 19 : 15)) << "' font-family='sans-serif' font-size='" << big << "' fill='white'>"
      << xml_text(t.title) << "</text>\n";
  out << "<text x='8' y='" << num(h + (t.legend ? 39 : 31)) << "' font-family='sans-serif' font-size='" << small << "' fill='white'>"
      << xml_text(t.caption.empty() ? "" : t.caption + (t.legend ? ". " : ""))
      << (t.legend ? "Arrow: start pose; blue: robot path; yellow/orange: left/right footprints; "
                     "dashed: ball path; red cross: touch"
                   : "")
      << (t.legend && !t.highlighted.empty() ? "; red band: " + xml_text(t.highlight_name) : std::string())
      << "</text>\n</svg>\n";
  return out.str();
}

std::string start_map_svg(const StartMap& m) {
  const View v{m.frame[0], m.frame[1], m.frame[2], m.frame[3], m.scale};
  const double w = (v.x1 - v.x0) * v.scale, h = (v.y1 - v.y0) * v.scale;
  std::ostringstream out;
  out << "<svg xmlns='http://www.w3.org/2000/svg' width='" << num(w) << "' height='" << num(h + 48)
      << "'>\n<rect width='100%' height='100%' fill='#2e7d32'/>\n";
  draw_field(out, v, h, w, m.field, m.goal_width);
  out << "<circle cx='" << num(v.px(m.ball.x)) << "' cy='" << num(v.py(m.ball.y)) << "' r='"
      << num(0.05 * v.scale) << "' fill='white' stroke='black'/>\n";
  static const char* const kColours[] = {"#e53935", "#ff9800", "#ffffff"};
  int counts[3] = {0, 0, 0};
  for (const StartMap::Point& p : m.points) {
    const int k = std::clamp(p.outcome, 0, 2);
    ++counts[k];
    out << "<circle cx='" << num(v.px(p.x)) << "' cy='" << num(v.py(p.y)) << "' r='5' fill='"
        << kColours[k] << "' stroke='black' stroke-width='0.5'/>\n";
  }
  out << "<rect y='" << num(h) << "' width='100%' height='48' fill='#1b5e20'/>\n";
  out << "<text x='8' y='" << num(h + 19) << "' font-family='sans-serif' font-size='14' fill='white'>"
      << xml_text(m.title) << "</text>\n";
  // The legend, best outcome first; an outcome without a name is not one this map has.
  const char* const colour_names[3] = {"red", "orange", "white"};
  std::string legend;
  for (int k = 2; k >= 0; --k) {
    if (m.names[static_cast<std::size_t>(k)].empty()) continue;
    legend += std::string(legend.empty() ? "" : ", ") + colour_names[k] + ": " +
              xml_text(m.names[static_cast<std::size_t>(k)]) + " (" + std::to_string(counts[k]) + ")";
  }
  out << "<text x='8' y='" << num(h + 39) << "' font-family='sans-serif' font-size='12' fill='white'>"
      << legend << "</text>\n</svg>\n";
  return out.str();
}

}  // namespace fsrl::sim
