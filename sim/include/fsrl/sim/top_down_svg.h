#pragma once
/// @file
/// A top-down picture of an episode as SVG: the field near the action, the goal, every footprint
/// where a foot landed, the robot's start pose and its path above the footprints, the ball's path
/// through the touch to where it stopped, a caption and a scale bar.

#include <optional>
#include <string>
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
};

/// The SVG document. Footprints are drawn where a foot's pose stays put between samples. Text is
/// escaped for XML.
std::string top_down_svg(const EpisodeTrace& trace);

}  // namespace fsrl::sim
