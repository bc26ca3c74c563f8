#include "mpi_cluster.h"

#include <mpi.h>

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <cstdlib>
#include <deque>
#include <exception>
#include <filesystem>
#include <list>
#include <mutex>
#include <thread>
#include <vector>

#include "fsrl/error.h"
#include "fsrl/run/checkpoint.h"
#include "fsrl/learning/parallel.h"
#include "fsrl/learning/record.h"
#include "fsrl/learning/sarsa.h"
#include "trial_messages.h"

namespace fsrl::trainer::mpi {
namespace {

constexpr int kTag = 7101;
// How often a running trial's rows go to rank 0.
constexpr auto kProgressEvery = std::chrono::milliseconds(100);

// An idle rank looks for messages after 1 ms, then ever less often up to every 10 ms, and at
// once again after a message: a few hundred wake-ups a second at most, not a core's worth of
// polling beside the trials.
class Backoff {
 public:
  void idle() {
    std::this_thread::sleep_for(wait_);
    wait_ = std::min(wait_ * 2, std::chrono::microseconds(10'000));
  }
  void busy() { wait_ = std::chrono::microseconds(1'000); }

 private:
  std::chrono::microseconds wait_{1'000};
};

void send(int to, const Bytes& bytes) {
  MPI_Send(bytes.data(), static_cast<int>(bytes.size()), MPI_CHAR, to, kTag, MPI_COMM_WORLD);
}

// Receives one message from `source` (or any) if one is waiting.
bool poll(int source, int& from, Bytes& bytes) {
  int flag = 0;
  MPI_Status status;
  MPI_Iprobe(source, kTag, MPI_COMM_WORLD, &flag, &status);
  if (!flag) return false;
  int n = 0;
  MPI_Get_count(&status, MPI_CHAR, &n);
  bytes.resize(static_cast<std::size_t>(n));
  MPI_Recv(bytes.data(), n, MPI_CHAR, status.MPI_SOURCE, kTag, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
  from = status.MPI_SOURCE;
  return true;
}

bool launched_by_mpi() {
  for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMIX_RANK", "PMI_SIZE"}) {
    if (std::getenv(v)) return true;
  }
  return false;
}

std::string trial_at(int trial, int rank) {
  return " (trial " + std::to_string(trial + 1) + ", on rank " + std::to_string(rank) + ")";
}

}  // namespace

// Rank 0's side: the queue of the current run's trials, the other ranks' idle threads.
class Cluster::Root : public TrialRunner {
 public:
  explicit Root(int size) : wanting_(static_cast<std::size_t>(size)), threads_(static_cast<std::size_t>(size)) {}

  int run(const std::vector<TrialOptions>& trials, int jobs, std::vector<TrialResult>& results) override;
  void shutdown();

 private:
  enum class Where { kPending, kHere, kRemote, kEnded };
  struct Run;
  void handle(Run& run, int from, std::span<const char> bytes);
  void finish_remote(Run& run, int jobs);

  std::vector<int> wanting_;  // per rank: threads that asked for a trial and got none yet
  std::vector<int> threads_;  // per rank: threads it runs trials on (its first request)
  std::uint64_t serial_ = 0;  // the current run
};

struct Cluster::Root::Run {
  const std::vector<TrialOptions>& trials;
  std::vector<TrialResult>& results;
  std::vector<TrialOptions> here;       // the trials as this process runs them (stop: `stop`)
  std::atomic<bool> stop{false};        // the user's stop or a trial's error: everyone stops
  std::mutex mutex;                     // guards what follows
  std::deque<int> pending;
  std::vector<Where> where;
  std::vector<int> rank;                // where a remote trial runs
  std::vector<Done> done;               // what a remote trial's rank said at its end
  int open = 0;                         // trials not ended
  std::exception_ptr error;

  Run(const std::vector<TrialOptions>& t, std::vector<TrialResult>& r) : trials(t), results(r) {}
  void end(int trial) {
    where[static_cast<std::size_t>(trial)] = Where::kEnded;
    --open;
  }
  void fail(std::exception_ptr e) {
    if (!error) error = std::move(e);
    stop = true;
  }
};

int Cluster::Root::run(const std::vector<TrialOptions>& trials, int jobs, std::vector<TrialResult>& results) {
  const int n = static_cast<int>(trials.size());
  const std::uint64_t serial = ++serial_;
  results.assign(trials.size(), TrialResult{});
  Run run(trials, results);
  run.here = trials;
  for (auto& t : run.here) t.stop = t.limits.stop = &run.stop;
  run.where.assign(trials.size(), Where::kPending);
  run.rank.assign(trials.size(), 0);
  run.done.assign(trials.size(), Done{});
  for (int t = 0; t < n; ++t) run.pending.push_back(t);
  run.open = n;
  const std::atomic<bool>* user_stop = trials.empty() ? nullptr : trials.front().stop;

  // This process's threads take trials from the same queue.
  const int local = std::max(1, std::min(jobs, n));
  std::vector<std::thread> pool;
  for (int j = 0; j < local; ++j) {
    pool.emplace_back([&run] {
      for (;;) {
        int t = 0;
        {
          std::lock_guard<std::mutex> lock(run.mutex);
          if (run.pending.empty() || run.stop) return;
          t = run.pending.front();
          run.pending.pop_front();
          run.where[static_cast<std::size_t>(t)] = Where::kHere;
        }
        try {
          run.results[static_cast<std::size_t>(t)] = run_trial(run.here[static_cast<std::size_t>(t)]);
        } catch (...) {
          std::lock_guard<std::mutex> lock(run.mutex);
          run.fail(std::current_exception());
        }
        std::lock_guard<std::mutex> lock(run.mutex);
        run.end(t);
      }
    });
  }

  bool stop_sent = false;
  Bytes bytes;
  Backoff backoff;
  for (;;) {
    bool busy = false;
    int from = 0;
    try {
      while (poll(MPI_ANY_SOURCE, from, bytes)) {
        busy = true;
        handle(run, from, bytes);
      }
    } catch (...) {
      std::lock_guard<std::mutex> lock(run.mutex);
      run.fail(std::current_exception());
    }
    if (user_stop && user_stop->load()) run.stop = true;
    if (run.stop && !stop_sent) {
      for (std::size_t r = 1; r < wanting_.size(); ++r) send(static_cast<int>(r), encode(Kind::kStop));
      stop_sent = true;
    }
    std::vector<std::pair<int, int>> jobs_out;  // (rank, trial)
    {
      std::lock_guard<std::mutex> lock(run.mutex);
      if (run.stop) {  // trials not started stay as their checkpoints have them
        for (const int t : run.pending) run.end(t);
        run.pending.clear();
      }
      for (std::size_t r = 1; r < wanting_.size() && !run.pending.empty(); ++r) {
        while (wanting_[r] > 0 && !run.pending.empty()) {
          const int t = run.pending.front();
          run.pending.pop_front();
          run.where[static_cast<std::size_t>(t)] = Where::kRemote;
          run.rank[static_cast<std::size_t>(t)] = static_cast<int>(r);
          --wanting_[r];
          jobs_out.emplace_back(static_cast<int>(r), t);
        }
      }
      if (run.open == 0) break;
    }
    for (const auto& [r, t] : jobs_out) {
      Job job;
      job.run = serial;
      job.trial = t;
      job.options = trials[static_cast<std::size_t>(t)];
      send(r, encode(job));
    }
    if (busy || !jobs_out.empty()) {
      backoff.busy();
    } else {
      backoff.idle();
    }
  }
  for (auto& th : pool) th.join();
  if (run.error) std::rethrow_exception(run.error);
  finish_remote(run, local);
  int threads = local;
  for (std::size_t r = 1; r < threads_.size(); ++r) threads += threads_[r];
  return std::min(threads, std::max(1, n));
}

void Cluster::Root::handle(Run& run, int from, std::span<const char> bytes) {
  const auto r = static_cast<std::size_t>(from);
  auto running_there = [&](std::uint64_t serial, int t) {
    if (serial != serial_) return false;  // a run that has ended: nothing waits for it
    if (t < 0 || t >= static_cast<int>(run.trials.size())) {
      throw Error("MPI training: rank " + std::to_string(from) + " reported trial " + std::to_string(t + 1) +
                  " of a run of " + std::to_string(run.trials.size()));
    }
    std::lock_guard<std::mutex> lock(run.mutex);
    return run.where[static_cast<std::size_t>(t)] == Where::kRemote && run.rank[static_cast<std::size_t>(t)] == from;
  };
  switch (kind_of(bytes)) {
    case Kind::kRequest: {
      const Request m = decode_request(bytes);
      if (threads_[r] == 0) threads_[r] = m.threads;
      wanting_[r] += m.threads;
      return;
    }
    case Kind::kProgress: {
      const ProgressRows m = decode_progress(bytes);
      if (!running_there(m.run, m.trial)) return;
      const TrialOptions& o = run.trials[static_cast<std::size_t>(m.trial)];
      if (!o.on_episode) return;
      const auto cols = static_cast<std::size_t>(m.columns);
      std::vector<double> row(cols);
      for (std::size_t i = 0; i * cols < m.rows.size(); ++i) {
        std::copy_n(m.rows.begin() + static_cast<std::ptrdiff_t>(i * cols), cols, row.begin());
        o.on_episode(m.first_episode + static_cast<std::int64_t>(i), row);
      }
      return;
    }
    case Kind::kDone: {
      Done m = decode_done(bytes);
      if (!running_there(m.run, m.trial)) return;
      std::lock_guard<std::mutex> lock(run.mutex);
      const std::string where = "trial " + std::to_string(m.trial + 1) + " on rank " + std::to_string(from) + ": ";
      if (m.outcome == Outcome::kScriptError) run.fail(std::make_exception_ptr(ScriptError(where + m.message)));
      if (m.outcome == Outcome::kError) run.fail(std::make_exception_ptr(Error(where + m.message)));
      if (m.outcome == Outcome::kDiverged) run.fail(std::make_exception_ptr(LearningDiverged(where + m.message)));
      const int t = m.trial;
      run.done[static_cast<std::size_t>(t)] = std::move(m);
      run.end(t);
      return;
    }
    default:
      throw Error("MPI training: rank " + std::to_string(from) + " sent an unexpected message during a run");
  }
}

// Rebuilds every trial that ran elsewhere from its final checkpoint, as a resumed trial would.
void Cluster::Root::finish_remote(Run& run, int jobs) {
  namespace fs = std::filesystem;
  std::vector<int> remote;
  for (std::size_t t = 0; t < run.trials.size(); ++t) {
    if (run.rank[t] != 0 && run.done[t].outcome == Outcome::kComplete) {
      remote.push_back(static_cast<int>(t));
    }
  }
  parallel_for(static_cast<int>(remote.size()), jobs, [&](int k) {
    const auto t = static_cast<std::size_t>(remote[static_cast<std::size_t>(k)]);
    TrialOptions o = run.trials[t];
    const std::string where = trial_at(static_cast<int>(t), run.rank[t]);
    if (o.checkpoint.empty()) throw Error("MPI training: a trial without a checkpoint cannot come back" + where);
    if (!fs::exists(o.checkpoint)) {
      throw Error(o.checkpoint + ": the trial's final checkpoint is not on rank 0" + where +
                  ": MPI training needs an output folder on a file system every rank shares");
    }
    const Checkpoint c = read_checkpoint(o.checkpoint);
    if (c.next_episode != c.episodes || c.seed != o.seed) {
      throw Error(o.checkpoint + ": the trial's checkpoint on rank 0 is not its final one" + where +
                  ": MPI training needs an output folder on a file system every rank shares");
    }
    o.resume = true;
    o.on_episode = nullptr;
    o.stop = o.limits.stop = nullptr;
    TrialResult r = run_trial(o);  // a finished checkpoint: rebuilt, not trained again
    if (!r.complete) throw Error(o.checkpoint + ": could not rebuild the trial from it" + where);
    const Done& d = run.done[t];
    r.seconds_sim = d.seconds_sim;
    r.seconds_lua = d.seconds_lua;
    r.seconds_learning = d.seconds_learning;
    r.seconds_total = d.seconds_total;
    r.decisions = d.decisions;
    run.results[t] = std::move(r);
  });
}

void Cluster::Root::shutdown() {
  for (std::size_t r = 1; r < wanting_.size(); ++r) send(static_cast<int>(r), encode(Kind::kShutdown));
  std::size_t gone = 0;
  Bytes bytes;
  int from = 0;
  Backoff backoff;
  while (gone + 1 < wanting_.size()) {
    if (!poll(MPI_ANY_SOURCE, from, bytes)) {
      backoff.idle();
      continue;
    }
    if (!bytes.empty() && bytes[0] == static_cast<char>(Kind::kBye)) ++gone;  // the rest is late news
  }
}

Cluster::Cluster(int rank, int size) : rank_(rank), size_(size) {
  if (rank_ == 0) root_ = std::make_unique<Root>(size_);
}

std::unique_ptr<Cluster> Cluster::join_if_launched(int* argc, char*** argv) {
  if (!launched_by_mpi()) return nullptr;
  int provided = 0;
  MPI_Init_thread(argc, argv, MPI_THREAD_FUNNELED, &provided);
  if (provided < MPI_THREAD_FUNNELED) {
    MPI_Finalize();
    throw Error("MPI training: the MPI library does not support MPI_THREAD_FUNNELED");
  }
  int rank = 0, size = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  return std::unique_ptr<Cluster>(new Cluster(rank, size));
}

Cluster::~Cluster() {
  if (rank_ == 0) {
    root_->shutdown();
  } else if (!served_) {
    serve(0, SandboxLimits{}, nullptr);  // say goodbye when rank 0 does
  }
  MPI_Finalize();
}

TrialRunner& Cluster::runner() {
  if (!root_) throw Error("MPI training: only rank 0 runs the command");
  return *root_;
}

namespace {

// A trial a worker rank was given, with its own stop flag.
struct Assigned {
  Job job;
  std::atomic<bool> stop{false};
};

}  // namespace

void Cluster::serve(int jobs, const SandboxLimits& limits, const std::atomic<bool>* stop) {
  served_ = true;
  std::mutex mutex;  // guards what follows
  std::condition_variable wake;
  std::deque<std::unique_ptr<Assigned>> queue;
  std::list<Assigned*> running;
  std::vector<Bytes> outbox;
  bool shutdown = false;

  auto post = [&](Bytes b) {
    std::lock_guard<std::mutex> lock(mutex);
    outbox.push_back(std::move(b));
  };
  auto work = [&] {
    for (;;) {
      std::unique_ptr<Assigned> a;
      {
        std::unique_lock<std::mutex> lock(mutex);
        wake.wait(lock, [&] { return shutdown || !queue.empty(); });
        if (shutdown) return;
        a = std::move(queue.front());
        queue.pop_front();
        running.push_back(a.get());
      }
      TrialOptions o = a->job.options;
      o.stop = o.limits.stop = &a->stop;
      o.limits.on_stuck = limits.on_stuck;
      ProgressRows rows;
      rows.run = a->job.run;
      rows.trial = a->job.trial;
      auto last = std::chrono::steady_clock::now();
      auto flush = [&] {
        if (rows.rows.empty()) return;
        post(encode(rows));
        rows.rows.clear();
        last = std::chrono::steady_clock::now();
      };
      o.on_episode = [&](std::int64_t episode, const std::vector<double>& row) {
        if (rows.rows.empty()) {
          rows.first_episode = episode;
          rows.columns = static_cast<std::int32_t>(row.size());
        }
        rows.rows.insert(rows.rows.end(), row.begin(), row.end());
        if (std::chrono::steady_clock::now() - last >= kProgressEvery) flush();
      };
      Done d;
      d.run = a->job.run;
      d.trial = a->job.trial;
      try {
        const TrialResult r = run_trial(o);
        d.outcome = r.complete ? Outcome::kComplete : Outcome::kStopped;
        d.seconds_sim = r.seconds_sim;
        d.seconds_lua = r.seconds_lua;
        d.seconds_learning = r.seconds_learning;
        d.seconds_total = r.seconds_total;
        d.decisions = r.decisions;
      } catch (const ScriptError& e) {
        d.outcome = Outcome::kScriptError;
        d.message = e.what();
      } catch (const LearningDiverged& e) {
        d.outcome = Outcome::kDiverged;
        d.message = e.what();
      } catch (const std::exception& e) {
        d.outcome = Outcome::kError;
        d.message = e.what();
      }
      flush();
      std::lock_guard<std::mutex> lock(mutex);
      outbox.push_back(encode(d));
      Request more;
      more.threads = 1;
      outbox.push_back(encode(more));
      running.remove(a.get());
    }
  };
  std::vector<std::thread> pool;
  for (int j = 0; j < jobs; ++j) pool.emplace_back(work);
  auto stop_all = [&] {
    for (auto& a : queue) a->stop = true;
    for (Assigned* a : running) a->stop = true;
  };

  if (jobs > 0) {
    Request hello;
    hello.threads = jobs;
    send(0, encode(hello));
  }
  Bytes bytes;
  int from = 0;
  Backoff backoff;
  while (!shutdown) {
    std::vector<Bytes> out;
    {
      std::lock_guard<std::mutex> lock(mutex);
      out.swap(outbox);
      if (stop && stop->load()) stop_all();
    }
    for (const Bytes& b : out) send(0, b);
    bool busy = !out.empty();
    while (!shutdown && poll(0, from, bytes)) {
      busy = true;
      const Kind kind = kind_of(bytes);
      std::lock_guard<std::mutex> lock(mutex);
      if (kind == Kind::kJob) {
        auto a = std::make_unique<Assigned>();
        a->job = decode_job(bytes);
        queue.push_back(std::move(a));
        wake.notify_one();
      } else if (kind == Kind::kStop) {
        stop_all();
      } else if (kind == Kind::kShutdown) {
        shutdown = true;
        stop_all();
        wake.notify_all();
      } else {
        throw Error("MPI training: rank 0 sent an unexpected message");
      }
    }
    if (busy) {
      backoff.busy();
    } else {
      backoff.idle();
    }
  }
  for (auto& th : pool) th.join();
  send(0, encode(Kind::kBye));
}

}  // namespace fsrl::trainer::mpi
