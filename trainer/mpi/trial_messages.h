#pragma once
// What the ranks of an MPI training run say to each other (mpi_cluster.cc), as bytes: no MPI
// here, so the encoding is tested without it. Every message starts with its Kind; a message
// that does not decode exactly (wrong kind, short, trailing bytes, absurd lengths) throws Error.
//
//   worker -> rank 0: kRequest (threads that want a trial), kProgress (curve rows of a running
//                     trial), kDone (a trial ended: how, and where its time went), kBye (stopped)
//   rank 0 -> worker: kJob (a trial to run), kStop (checkpoint and stop running trials),
//                     kShutdown (no more work: stop, then say kBye)

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "fsrl/run/trial.h"

namespace fsrl::trainer::mpi {

enum class Kind : std::uint8_t { kRequest = 1, kJob, kProgress, kDone, kStop, kShutdown, kBye };

using Bytes = std::vector<char>;

struct Request {
  std::int32_t threads = 0;  ///< how many more trials the worker can run now
};

/// One trial of one run. The options' data travel (scenario, seed, episodes, kernel, checkpoint,
/// checkpoint_every, resume, the sandbox's memory, instruction and time limits); the worker
/// supplies the callbacks and the stop flag.
struct Job {
  std::uint64_t run = 0;
  std::int32_t trial = 0;
  TrialOptions options;
};

struct ProgressRows {
  std::uint64_t run = 0;
  std::int32_t trial = 0;
  std::int64_t first_episode = 0;    ///< the episode of the first row
  std::int32_t columns = 0;
  std::vector<double> rows;          ///< rows x columns
};

enum class Outcome : std::uint8_t { kComplete = 1, kStopped, kScriptError, kError, kDiverged };

struct Done {
  std::uint64_t run = 0;
  std::int32_t trial = 0;
  Outcome outcome = Outcome::kComplete;
  std::string message;  ///< the error's text (kScriptError, kError, kDiverged)
  double seconds_sim = 0, seconds_lua = 0, seconds_learning = 0, seconds_total = 0;
  std::int64_t decisions = 0;
};

Bytes encode(const Request& m);
Bytes encode(const Job& m);
Bytes encode(const ProgressRows& m);
Bytes encode(const Done& m);
/// kStop, kShutdown, kBye: nothing but the kind.
Bytes encode(Kind bare);

/// @throws Error if empty or not a known kind.
Kind kind_of(std::span<const char> bytes);
/// @throws Error if the bytes are not exactly one message of that kind.
Request decode_request(std::span<const char> bytes);
Job decode_job(std::span<const char> bytes);
ProgressRows decode_progress(std::span<const char> bytes);
Done decode_done(std::span<const char> bytes);

}  // namespace fsrl::trainer::mpi
