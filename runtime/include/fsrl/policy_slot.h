#pragma once
/// @file
/// Hot-swap: a slot holding the published policy snapshot, swapped while other threads decide.
///
/// Guarantees:
///  - A decision sees exactly one snapshot, the old or the new, never a mix: it pins the
///    snapshot (a hazard pointer) before deciding and releases it after its callback returns.
///  - publish() retires the previous snapshot only when no reader can still use it; the
///    snapshot holds the Policy, which holds its BasisPlugin, so a plugin library is unloaded
///    only after the last decision that may run its code has finished.
///  - Only fully built Policies are published: validation happens before (Policy::create,
///    untrusted_load.h), never on the reader side.
///
/// Thread safety: decide() may be called concurrently by any number of threads, each with its
/// own Reader. publish() may be called from any thread; publishes are serialised.
/// Real-time safety: decide() allocates nothing, takes no lock and never blocks on a writer
/// (it retries only if a publish lands between its two loads). publish() allocates, and blocks
/// until the readers of the previous snapshot have finished their decision.

#include <atomic>
#include <cstdint>
#include <memory>
#include <mutex>
#include <span>
#include <vector>

#include "fsrl/policy.h"
#include "fsrl/export.h"

namespace fsrl {

class FSRL_API PolicySlot {
 public:
  /// `max_readers` bounds the number of Readers alive at once; every snapshot preallocates one
  /// Workspace per reader so that a swap to another layout needs no allocation when deciding.
  /// @throws Error if `initial` is null or max_readers is 0.
  explicit PolicySlot(std::shared_ptr<const Policy> initial, std::size_t max_readers = 16);
  /// Precondition: no Reader is alive.
  ~PolicySlot();
  PolicySlot(const PolicySlot&) = delete;
  PolicySlot& operator=(const PolicySlot&) = delete;

  /// One per deciding thread. Move-only; releases its reader slot when destroyed.
  class Reader {
   public:
    Reader(Reader&& o) noexcept : slot_(o.slot_), index_(o.index_) { o.slot_ = nullptr; }
    Reader& operator=(Reader&&) = delete;
    Reader(const Reader&) = delete;
    ~Reader();

   private:
    friend class PolicySlot;
    Reader(PolicySlot* slot, std::size_t index) : slot_(slot), index_(index) {}
    PolicySlot* slot_;
    std::size_t index_;
  };

  /// Claims a reader slot. Not real-time safe. @throws Error if all slots are taken.
  Reader reader();

  /// Decides on the current snapshot and, if the decision succeeded, calls
  /// `use(const Policy&, const Workspace&, std::uint64_t version)` while the snapshot is pinned:
  /// read actions and Q-values there. Real-time safe if `use` is.
  template <typename Use>
  DecideStatus decide(Reader& reader, std::span<const double> state, Use&& use) noexcept;

  /// Pins the current snapshot and calls `fn(const Policy&, Workspace&, std::uint64_t version)`
  /// with it, returning what `fn` returns: everything `fn` does sees that one snapshot, so a
  /// state read by the model's own names (its dimension order) is decided by that model, never
  /// by one swapped in meanwhile. Call fsrl::decide(policy, state, workspace) inside. The pin
  /// is released when `fn` returns or throws; a publish waits for it. Real-time safe if `fn` is.
  template <typename Fn>
  decltype(auto) with_current(Reader& reader, Fn&& fn);

  /// Publishes `next` (already validated) and returns its version (1 for the initial policy,
  /// then increasing). Blocks until the previous snapshot is unused, then frees it.
  /// @throws Error if next is null.
  std::uint64_t publish(std::shared_ptr<const Policy> next);

  /// Version of the current snapshot.
  std::uint64_t version() const;
  /// The current policy (shared ownership, for inspection). Not real-time safe.
  std::shared_ptr<const Policy> current() const;

 private:
  struct Snapshot {
    std::shared_ptr<const Policy> policy;
    std::vector<Workspace> workspaces;  // one per reader slot
    std::uint64_t version;
  };
  // One cache line per reader: the snapshot it has pinned (null when idle) and whether the slot
  // is claimed.
  struct alignas(64) Hazard {
    std::atomic<Snapshot*> pinned{nullptr};
    std::atomic<bool> claimed{false};
  };

  Snapshot* make_snapshot(std::shared_ptr<const Policy> policy, std::uint64_t version) const;

  std::size_t max_readers_;
  std::unique_ptr<Hazard[]> hazards_;
  std::atomic<Snapshot*> current_;
  mutable std::mutex publish_mutex_;  // writers only; readers never touch it
};

template <typename Fn>
decltype(auto) PolicySlot::with_current(Reader& reader, Fn&& fn) {
  Hazard& h = hazards_[reader.index_];
  // Pin: announce the snapshot, then check it is still current. A writer that swapped in
  // between is seen by the second load; one that swaps after it will see the pin.
  Snapshot* s = current_.load(std::memory_order_seq_cst);
  for (;;) {
    h.pinned.store(s, std::memory_order_seq_cst);
    Snapshot* again = current_.load(std::memory_order_seq_cst);
    if (again == s) break;
    s = again;
  }
  struct Unpin {
    Hazard& h;
    ~Unpin() { h.pinned.store(nullptr, std::memory_order_release); }
  } unpin{h};
  return fn(static_cast<const Policy&>(*s->policy), s->workspaces[reader.index_], s->version);
}

template <typename Use>
DecideStatus PolicySlot::decide(Reader& reader, std::span<const double> state, Use&& use) noexcept {
  return with_current(reader, [&](const Policy& p, Workspace& ws, std::uint64_t version) {
    const DecideStatus status = fsrl::decide(p, state, ws);
    if (status == DecideStatus::kOk) use(p, static_cast<const Workspace&>(ws), version);
    return status;
  });
}

}  // namespace fsrl
