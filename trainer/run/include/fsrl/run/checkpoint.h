#pragma once
/// @file
/// Training checkpoints (HDF5, written atomically: a reader sees the previous checkpoint or the
/// complete new one, never a partial file, even after SIGKILL). A checkpoint is taken at an
/// episode boundary, where the traces are empty, so it holds everything a trial needs to go on
/// exactly as if never stopped: weights, the episode counter (the exploration schedule's
/// position), both random generators, the curve so far, and what it was made from (scenario and
/// plugin hashes, kernel, seed, planned episodes).

#include <cstdint>
#include <string>
#include <vector>

namespace fsrl::trainer {

struct Checkpoint {
  std::string scenario_hash, plugin_hash, kernel;
  std::uint64_t seed = 0;
  std::int64_t episodes = 0;      ///< planned
  std::int64_t next_episode = 0;  ///< episodes done
  std::string rng_start, rng_explore;
  std::vector<float> weights;     ///< the learner's fused weights
  std::vector<std::string> columns;
  std::vector<double> curve;      ///< next_episode x columns
  std::vector<double> recent;     ///< last distinct states decided on (golden examples), flat
};

/// @throws Error naming the path.
void write_checkpoint(const std::string& path, const Checkpoint& c);
/// Reads and checks every field. @throws Error naming the path and the field.
Checkpoint read_checkpoint(const std::string& path);

}  // namespace fsrl::trainer
