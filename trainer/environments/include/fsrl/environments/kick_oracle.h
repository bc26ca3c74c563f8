#pragma once
/// @file
/// A controller for the in-walk kick that knows the world: it reads the kick environment's own
/// observation (robot pose, ball, target), not the task's features, walks to a point behind the
/// ball on the ball-to-target line with one foot lined up, turns to the target and walks through
/// the ball at full speed. Its candidates vary the foot, its lateral offset and the stand-off,
/// so `evaluate --oracle`, trying every candidate from every start and keeping the best, measures
/// what is physically possible from the scenario's starts within its command ranges (the ceiling
/// a learner is judged against). Commands are continuous within the ranges (a learner's are the
/// scenario's discrete action values).
/// Thread safety: one per environment.

#include <span>
#include <vector>

#include "fsrl/learning/episode.h"
#include "fsrl/environments/kick_environment.h"

namespace fsrl::trainer {

struct KickOracleParams {
  int foot = +1;            ///< +1: the left foot kicks, -1: the right
  double offset = 0.045;    ///< lateral offset of the robot's centre from the ball's line [m]
  double standoff = 0.25;   ///< the pre-kick point's distance behind the ball [m]
  double kick_speed = 0.12; ///< forward speed through the ball [m/s] (clamped to the range)
};

/// Candidate `index` of the search: feet x offsets x stand-offs; false past the last.
bool kick_oracle_candidate(int index, KickOracleParams& params);

class KickOracle final : public Chooser {
 public:
  /// `ranges` are the commands' [min, max] in SI, in the environment's output order (vx, vy,
  /// vtheta). The environment must outlive the oracle.
  KickOracle(const KickEnvironment& env, const KickOracleParams& params,
             std::vector<CommandRange> ranges);
  void begin(std::span<const double> state, std::span<double> command) override;
  void next(std::span<const double> rewards, std::span<const double> state, Ending ending,
            std::span<double> command) override;

 private:
  void decide(std::span<double> command);
  const KickEnvironment& env_;
  KickOracleParams p_;
  std::vector<CommandRange> ranges_;
  bool kicking_ = false;
};

}  // namespace fsrl::trainer
