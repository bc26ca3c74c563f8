#pragma once
/// @file
/// The calibration experiment: a robot walking straight at full speed towards the ball from the
/// paper's start (1 m behind it, facing the goal), for a grid of lateral offsets (which part of
/// which foot meets the ball) and start distances (the gait's timing at the touch). The best
/// roll distance of a well-timed central kick is the task's maximum (the paper: 1.5 m).

#include <vector>

#include "fsrl/sim/world.h"

namespace fsrl::sim {

struct KickTrial {
  double lateral_offset = 0;  ///< robot's y at the start [m] (ball on the x axis)
  double start_distance = 0;  ///< robot's distance behind the ball at the start [m]
  bool touched = false;
  int phases = 0;             ///< phases walked until the touch
  Outcome outcome;
};

/// Runs one straight full-speed walk per (offset, distance) pair. Deterministic.
std::vector<KickTrial> kick_sweep(const WorldParams& params, const std::vector<double>& offsets,
                                  const std::vector<double>& start_distances);

}  // namespace fsrl::sim
