#pragma once
/// @file
/// A top-down picture of an episode as SVG: the field near the action, the goal, every footprint
/// where a foot landed, the robot's start pose and its path above the footprints, the ball's path
/// through the touch to where it stopped, a caption and a scale bar.

#include <array>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "fsrl/sim/world.h"

namespace fsrl::sim {

struct EpisodeTrace {
  std::vector<Observation> samples;  ///< in time order (World::set_trace)
  FieldParams field;
  double goal_width = 1.5;
  std::string title;
  /// The ball's first touch and where it came to rest (World::outcome). The roll between the last
  /// sample and the rest is drawn straight: after the touch the world's fast path glides the ball
  /// along a line without samples.
  std::optional<Outcome> outcome;
  std::string caption;  ///< a second line under the title (e.g. "goal, DistanceError 0.08")
  /// Where the ball lay when a foot pushed it, each push of an episode that plays on (drawn as
  /// red crosses; the first touch's cross of `outcome` is drawn either way).
  std::vector<Vec3d> touches;
  /// Stretches of the episode to shade [s, from its start], e.g. a scenario's fault state: the
  /// robot's path between their times is drawn under a wide red band named `highlight_name`.
  std::vector<std::pair<double, double>> highlighted;
  std::string highlight_name;
  /// The frame drawn [m]: x0, y0, x1, y1; unset: the action and the goal, with a margin. A fixed
  /// frame and scale draw episodes side by side at the same size (galleries).
  std::optional<std::array<double, 4>> frame;
  double scale = 400;   ///< pixels per metre
  bool legend = true;   ///< the legend line under the caption
};

/// The SVG document. Footprints are drawn where a foot's pose stays put between samples. Text is
/// escaped for XML.
std::string top_down_svg(const EpisodeTrace& trace);

/// A map of where episodes started and how each went, over the field near the goal.
struct StartMap {
  struct Point {
    double x = 0, y = 0;  ///< the robot's start [m]
    int outcome = 0;      ///< 0, 1 or 2: drawn red, orange, white (names[outcome])
  };
  std::vector<Point> points;
  Vec3d ball;                         ///< the ball's start
  std::array<double, 4> frame{};      ///< x0, y0, x1, y1 [m]
  double scale = 150;                 ///< pixels per metre
  FieldParams field;
  double goal_width = 1.5;
  std::string title;
  std::array<std::string, 3> names = {"failed", "partly", "succeeded"};  ///< empty: not in the legend
};

/// The SVG document; text is escaped for XML.
std::string start_map_svg(const StartMap& map);

}  // namespace fsrl::sim
