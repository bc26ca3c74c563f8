#pragma once
// fsrl-train over MPI (docs/scale-out.md). Every rank runs the same command line; rank 0 runs
// the command itself, and each other rank serves trials: rank 0 hands out one trial at a time
// to whichever thread of whichever rank asks (a dynamic queue, so slow trials do not idle the
// others), rank 0's own threads included. A trial runs as run_trial() would run it anywhere
// (its own seed, its own checkpoint, written by the rank that runs it); its curve rows come to
// rank 0 for the progress bars as they happen; when it ends, rank 0 reads its final checkpoint
// and rebuilds the result from it, which is bit for bit the one the trial had (trial.h), and
// writes every output as a single process would. So the output folder must be on a file
// system every rank sees (a cluster's shared file system): a checkpoint that is not there, or
// not complete, is an error naming it.
//
// A rank that dies makes mpirun end the job (MPI's model); the same command with --resume
// continues every trial from its last checkpoint. Errors in a trial (a scenario error, a bad
// checkpoint) stop the other trials at their next checkpoint and reach rank 0's caller with
// the trial's message.
//
// Thread safety: create, use and destroy the Cluster on one thread (MPI_THREAD_FUNNELED: only
// that thread calls MPI); trials run on other threads.

#include <atomic>
#include <memory>

#include "fsrl/scenario/lua_sandbox.h"
#include "fsrl/run/trial_runner.h"

namespace fsrl::trainer::mpi {

class Cluster {
 public:
  /// Joins the MPI job if an MPI launcher started this process (mpirun, srun: their environment
  /// variables OMPI_COMM_WORLD_SIZE, PMIX_RANK or PMI_SIZE), else returns null and never
  /// initialises MPI, so the command works as without MPI.
  /// @throws Error if MPI cannot give the thread support it needs.
  static std::unique_ptr<Cluster> join_if_launched(int* argc, char*** argv);
  /// Rank 0: tells every other rank to stop and waits until they have. Then MPI_Finalize.
  ~Cluster();
  Cluster(const Cluster&) = delete;
  Cluster& operator=(const Cluster&) = delete;

  int rank() const { return rank_; }
  int size() const { return size_; }
  /// Rank 0: the runner that spreads trials over every rank (RunOptions::runner).
  TrialRunner& runner();
  /// Every other rank: runs the trials rank 0 hands out on `jobs` threads until rank 0 is done.
  /// `limits`: this process's sandbox handler (on_stuck) for every trial; `stop`: this process's
  /// own stop request (a signal), which stops its running trials at their next checkpoint.
  void serve(int jobs, const SandboxLimits& limits, const std::atomic<bool>* stop);

  class Root;

 private:
  Cluster(int rank, int size);
  int rank_, size_;
  bool served_ = false;
  std::unique_ptr<Root> root_;
};

}  // namespace fsrl::trainer::mpi
