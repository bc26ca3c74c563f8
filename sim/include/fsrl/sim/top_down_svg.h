#pragma once
/// @file
/// A top-down picture of an episode as SVG: the field near the action, the goal, the robot's
/// path, every footprint where a foot landed, the ball's path and where it stopped.

#include <string>
#include <vector>

#include "fsrl/sim/world.h"

namespace fsrl::sim {

struct EpisodeTrace {
  std::vector<Observation> samples;  ///< in time order (World::set_trace)
  FieldParams field;
  double goal_width = 1.5;
  std::string title;
};

/// The SVG document. Footprints are drawn where a foot's pose stays put between samples.
std::string top_down_svg(const EpisodeTrace& trace);

}  // namespace fsrl::sim
