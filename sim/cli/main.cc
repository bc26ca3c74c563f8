// fsrl-sim: run an episode of the in-walk-kick world with a scripted approach or given commands,
// print what happened, draw it top-down (SVG), and replay it in 3-D (HTML) with its samples as
// numbers (CSV).
#include <CLI/CLI.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "fsrl/sim/replay.h"
#include "fsrl/sim/top_down_svg.h"
#include "fsrl/sim/world.h"

namespace {

using namespace fsrl::sim;

// Commands file: one phase per line, "vx,vy,vtheta" in mm/s, mm/s, deg/s (the paper's units).
std::vector<WalkCommand> read_commands(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot open commands file '" + path + "'");
  std::vector<WalkCommand> out;
  std::string line;
  for (int n = 1; std::getline(in, line); ++n) {
    if (line.empty() || line[0] == '#') continue;
    double c[3];
    char sep1 = 0, sep2 = 0;
    std::istringstream ss(line);
    if (!(ss >> c[0] >> sep1 >> c[1] >> sep2 >> c[2]) || sep1 != ',' || sep2 != ',') {
      throw std::runtime_error(path + ":" + std::to_string(n) + ": expected vx,vy,vtheta");
    }
    const WalkCommand command{c[0] / 1000, c[1] / 1000, c[2] * M_PI / 180};
    if (!std::isfinite(command.vtheta)) {  // vx and vy cannot overflow; vtheta * pi can
      std::ostringstream m;
      m << path << ":" << n << ": vtheta " << c[2] << " deg/s is out of range";
      throw std::runtime_error(m.str());
    }
    out.push_back(command);
  }
  return out;
}

// A scripted approach: walk at full speed, steering so that the left foot lines up with the
// ball and the body faces the target.
WalkCommand scripted(const Observation& o) {
  const double c = std::cos(o.robot.theta), s = std::sin(o.robot.theta);
  const double dx = o.ball.x - o.robot.x, dy = o.ball.y - o.robot.y;
  const double by = -s * dx + c * dy;  // ball's lateral offset in the robot frame
  const double heading = std::atan2(o.target_y - o.ball.y, o.target_x - o.ball.x);
  const double turn = std::remainder(heading - o.robot.theta, 2 * M_PI);
  return {0.12, std::clamp(2.0 * (by - 0.05), -0.05, 0.05), std::clamp(1.5 * turn, -0.5, 0.5)};
}

// The replay's samples: time, the ball's centre and every body's origin [s, m], exact.
void write_samples_csv(const std::string& path, const ReplayEpisode& e) {
  std::ofstream out(path);
  out << "time,ball_x,ball_y,ball_z";
  for (const char* b : {"torso", "left_foot", "right_foot", "left_thigh", "left_tibia", "right_thigh", "right_tibia"}) {
    out << "," << b << "_x," << b << "_y," << b << "_z";
  }
  out << "\n";
  char buf[64];
  auto put = [&](double v) {
    std::snprintf(buf, sizeof buf, ",%.17g", v);
    out << buf;
  };
  for (const ReplayFrame& f : e.frames) {
    std::snprintf(buf, sizeof buf, "%.17g", f.time);
    out << buf;
    for (const Vec3d& v : {f.ball, f.bodies.torso.origin, f.bodies.left_foot.origin, f.bodies.right_foot.origin,
                           f.bodies.left_thigh.origin, f.bodies.left_tibia.origin, f.bodies.right_thigh.origin,
                           f.bodies.right_tibia.origin}) {
      put(v.x);
      put(v.y);
      put(v.z);
    }
    out << "\n";
  }
  if (!out) throw std::runtime_error(path + ": cannot write the samples");
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"fsrl-sim: the in-walk-kick world (Simbody)"};
  app.set_version_flag("--version", "fsrl-sim " FSRL_VERSION);
  app.set_help_all_flag("--help-all", "Print the help of every subcommand and exit (the man page's text)");
  app.require_subcommand(1);
  auto* ep = app.add_subcommand("episode", "Run one episode and draw it top-down (SVG).");
  std::vector<double> robot = {2.5, 0.0, 180.0}, ball = {1.5, 0.0};
  std::string commands, svg = "episode.svg";
  int max_phases = 80;
  ep->add_option("--robot", robot, "robot start x,y [m], theta [deg]")->expected(3)->delimiter(',')
      ->capture_default_str();
  ep->add_option("--ball", ball, "ball x,y [m] (goal centre at 0,0)")->expected(2)->delimiter(',')
      ->capture_default_str();
  ep->add_option("--commands", commands,
                 "file of commands, one phase per line: vx,vy,vtheta in mm/s, mm/s, deg/s "
                 "(default: a scripted approach)");
  ep->add_option("--svg", svg, "picture to write")->capture_default_str();
  std::string html, csv;
  ep->add_option("--html", html, "3-D replay to write: one self-contained page (three.js inlined) that opens offline");
  ep->add_option("--csv", csv, "the replay's samples to write as numbers: time, the ball and every body's origin");
  ep->add_option("--max-phases", max_phases, "phase limit")->capture_default_str();
  int rc = 0;
  ep->callback([&] {
    try {
      World world;
      EpisodeTrace trace;
      trace.field = world.params().field;
      const bool replay = !html.empty() || !csv.empty();
      ReplayRecorder recorder;
      world.set_trace([&](const Observation& o) {
        trace.samples.push_back(o);
        if (replay) recorder.sample(world, o);
      });
      Observation o = world.reset({{robot[0], robot[1], robot[2] * M_PI / 180}, ball[0], ball[1], 0, 0});
      trace.samples.push_back(o);
      if (replay) recorder.begin("fsrl-sim episode", world, o);
      const auto given = commands.empty() ? std::vector<WalkCommand>{} : read_commands(commands);
      int phase = 0;
      bool touched = false;
      double world_touch_time = 0;
      Foot world_touch_foot = Foot::kLeft;
      for (; phase < max_phases; ++phase) {
        const WalkCommand c = commands.empty()                 ? scripted(o)
                              : phase < static_cast<int>(given.size()) ? given[phase]
                                                                 : WalkCommand{};
        const double phase_start = o.time;
        const StepResult r = world.step(c);
        if (replay) recorder.decision(phase_start, phase + 1, r.command);
        o = r.observation;
        if (r.events.touched) {
          touched = true;
          world_touch_time = r.events.touch_time;
          world_touch_foot = r.events.touch_foot;
          std::printf("touch in phase %d at t = %.3f s by the %s foot\n", phase + 1,
                      r.events.touch_time, r.events.touch_foot == Foot::kLeft ? "left" : "right");
          break;
        }
        if (r.events.robot_off_field || r.events.ball_off_field) {
          std::printf("left the field in phase %d\n", phase + 1);
          break;
        }
      }
      char title[160], outcome[160];
      if (touched) {
        const Outcome out = world.outcome();
        trace.outcome = out;  // the picture draws the touch and the path to where it rests
        std::snprintf(outcome, sizeof outcome, "ball rolled %.3f m, heading %.1f deg, rests at (%.3f, %.3f)", out.distance,
                      out.direction * 180 / M_PI, out.rest_position.x, out.rest_position.y);
        std::snprintf(title, sizeof title, "touch in phase %d, roll %.2f m", phase + 1, out.distance);
        if (replay) recorder.touch(world_touch_time, world_touch_foot, out.touch_position);
      } else {
        std::snprintf(outcome, sizeof outcome, "no touch in %d phases", phase);
        std::snprintf(title, sizeof title, "no touch in %d phases", phase);
      }
      std::printf("%s\n", outcome);
      trace.title = title;
      std::ofstream(svg) << top_down_svg(trace);
      std::printf("wrote %s\n", svg.c_str());
      if (replay) {
        ReplayPage page;
        page.title = std::string("fsrl-sim episode: ") + title;
        page.field = world.params().field;
        page.ball_radius = world.params().ball.radius;
        page.episodes.push_back(recorder.finish(world, outcome));
        page.episodes.back().title = title;
        if (!html.empty()) {
          std::ofstream out(html);
          out << replay_html(page);
          if (!out) throw std::runtime_error(html + ": cannot write the replay");
          std::printf("wrote %s (%zu frames)\n", html.c_str(), page.episodes.back().frames.size());
        }
        if (!csv.empty()) {
          write_samples_csv(csv, page.episodes.back());
          std::printf("wrote %s\n", csv.c_str());
        }
      }
    } catch (const std::exception& e) {
      std::fprintf(stderr, "error: %s\n", e.what());
      rc = 1;
    }
  });
  CLI11_PARSE(app, argc, argv);
  return rc;
}
