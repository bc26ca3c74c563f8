#include "fsrl/sim/kick_sweep.h"

#include <cmath>

namespace fsrl::sim {

std::vector<KickTrial> kick_sweep(const WorldParams& params, const std::vector<double>& offsets,
                                  const std::vector<double>& start_distances) {
  constexpr double kBallX = 1.5;  // the paper: ball 1.5 m from the goal centre at (0, 0)
  std::vector<KickTrial> trials;
  for (const double offset : offsets) {
    for (const double distance : start_distances) {
      KickTrial trial{offset, distance, false, 0, {}};
      World world(params);
      world.reset({{kBallX + distance, offset, M_PI}, kBallX, 0.0, 0.0, 0.0});
      for (int phase = 1; phase <= 80; ++phase) {
        const StepResult r = world.step({params.walk.max_forward, 0.0, 0.0});
        if (r.events.touched) {
          trial.touched = true;
          trial.phases = phase;
          trial.outcome = world.outcome();
          break;
        }
        if (r.events.robot_off_field || r.events.ball_off_field) break;
      }
      trials.push_back(trial);
    }
  }
  return trials;
}

}  // namespace fsrl::sim
