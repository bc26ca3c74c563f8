#pragma once
/// @file
/// An oracle: a controller that knows its environment's world (the kick: kick_oracle.h), the
/// ceiling evaluate --oracle measures. An optional part of an environment
/// (Environment::oracle); evaluation tries every candidate from every start and keeps the best.
/// Thread safety: that of its environment. Not real-time.

#include <memory>
#include <vector>

#include "fsrl/learning/episode.h"

namespace fsrl::trainer {

/// The range of one command, in SI units.
struct CommandRange {
  double min = 0, max = 0;
};

class Oracle {
 public:
  virtual ~Oracle() = default;
  /// Candidate `index` of the search, deciding within `ranges` (SI, the environment's outputs()
  /// order) and reading the environment, which must outlive it; nullptr past the last one.
  virtual std::unique_ptr<Chooser> candidate(int index, const std::vector<CommandRange>& ranges) const = 0;
};

}  // namespace fsrl::trainer
