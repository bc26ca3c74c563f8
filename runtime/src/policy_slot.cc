#include "fsrl/policy_slot.h"

#include <thread>

#include "fsrl/error.h"

namespace fsrl {

PolicySlot::PolicySlot(std::shared_ptr<const Policy> initial, std::size_t max_readers)
    : max_readers_(max_readers), hazards_(new Hazard[max_readers == 0 ? 1 : max_readers]) {
  if (initial == nullptr) throw Error("policy slot: no initial policy");
  if (max_readers == 0) throw Error("policy slot: max_readers must be at least 1");
  current_.store(make_snapshot(std::move(initial), 1));
}

PolicySlot::~PolicySlot() { delete current_.load(); }

PolicySlot::Reader::~Reader() {
  if (slot_ != nullptr) slot_->hazards_[index_].claimed.store(false, std::memory_order_release);
}

PolicySlot::Reader PolicySlot::reader() {
  for (std::size_t i = 0; i < max_readers_; ++i) {
    bool expected = false;
    if (hazards_[i].claimed.compare_exchange_strong(expected, true)) return Reader(this, i);
  }
  throw Error("policy slot: all " + std::to_string(max_readers_) +
              " reader slots are taken (raise max_readers)");
}

PolicySlot::Snapshot* PolicySlot::make_snapshot(std::shared_ptr<const Policy> policy,
                                                std::uint64_t version) const {
  auto s = std::make_unique<Snapshot>();
  s->workspaces.reserve(max_readers_);
  for (std::size_t i = 0; i < max_readers_; ++i) s->workspaces.emplace_back(*policy);
  s->policy = std::move(policy);
  s->version = version;
  return s.release();
}

std::uint64_t PolicySlot::publish(std::shared_ptr<const Policy> next) {
  if (next == nullptr) throw Error("policy slot: cannot publish a null policy");
  std::lock_guard<std::mutex> lock(publish_mutex_);
  const std::uint64_t version = current_.load()->version + 1;
  Snapshot* fresh = make_snapshot(std::move(next), version);
  Snapshot* old = current_.exchange(fresh, std::memory_order_seq_cst);
  // Retire: wait for every reader that pinned the old snapshot to finish its decision.
  for (std::size_t i = 0; i < max_readers_; ++i) {
    while (hazards_[i].pinned.load(std::memory_order_seq_cst) == old) std::this_thread::yield();
  }
  delete old;
  return version;
}

std::uint64_t PolicySlot::version() const {
  std::lock_guard<std::mutex> lock(publish_mutex_);
  return current_.load()->version;
}

std::shared_ptr<const Policy> PolicySlot::current() const {
  std::lock_guard<std::mutex> lock(publish_mutex_);
  return current_.load()->policy;
}

}  // namespace fsrl
