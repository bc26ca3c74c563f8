#include "trial_messages.h"

#include <cstring>
#include <type_traits>

#include "fsrl/error.h"

namespace fsrl::trainer::mpi {
namespace {

// Longest string or row block a message may carry: far beyond paths and error texts, far below
// what would exhaust memory.
constexpr std::uint64_t kMaxLength = std::uint64_t{64} << 20;

class Writer {
 public:
  explicit Writer(Kind k) {
    bytes_.reserve(256);
    put(static_cast<std::uint8_t>(k));
  }
  template <class T>
  void put(T v) {
    static_assert(std::is_trivially_copyable_v<T>);
    append(&v, sizeof v);
  }
  void put(const std::string& s) {
    put(static_cast<std::uint64_t>(s.size()));
    append(s.data(), s.size());
  }
  void put(const std::vector<double>& v) {
    put(static_cast<std::uint64_t>(v.size()));
    append(v.data(), v.size() * sizeof(double));
  }
  Bytes take() { return std::move(bytes_); }

 private:
  void append(const void* p, std::size_t n) {
    if (n == 0) return;
    const std::size_t at = bytes_.size();
    bytes_.resize(at + n);
    std::memcpy(bytes_.data() + at, p, n);
  }
  Bytes bytes_;
};

class Reader {
 public:
  Reader(std::span<const char> bytes, Kind expected) : bytes_(bytes) {
    if (kind_of(bytes) != expected) fail("a message of another kind");
    at_ = 1;
  }
  template <class T>
  T get() {
    static_assert(std::is_trivially_copyable_v<T>);
    need(sizeof(T));
    T v;
    std::memcpy(&v, bytes_.data() + at_, sizeof v);
    at_ += sizeof v;
    return v;
  }
  std::string get_string() {
    const std::uint64_t n = length(1);
    std::string s(bytes_.data() + at_, n);
    at_ += n;
    return s;
  }
  std::vector<double> get_doubles() {
    const std::uint64_t n = length(sizeof(double));
    std::vector<double> v(n);
    std::memcpy(v.data(), bytes_.data() + at_, n * sizeof(double));
    at_ += n * sizeof(double);
    return v;
  }
  void finish() const {
    if (at_ != bytes_.size()) fail("trailing bytes");
  }

 private:
  std::uint64_t length(std::size_t unit) {
    const auto n = get<std::uint64_t>();
    if (n > kMaxLength) fail("a length of " + std::to_string(n));
    need(n * unit);
    return n;
  }
  void need(std::uint64_t n) const {
    if (bytes_.size() - at_ < n) fail("a truncated message");
  }
  [[noreturn]] static void fail(const std::string& what) {
    throw Error("MPI training: malformed message between ranks (" + what + ")");
  }
  std::span<const char> bytes_;
  std::size_t at_ = 0;
};

}  // namespace

Kind kind_of(std::span<const char> bytes) {
  if (bytes.empty()) throw Error("MPI training: malformed message between ranks (empty)");
  const auto k = static_cast<std::uint8_t>(bytes[0]);
  if (k < static_cast<std::uint8_t>(Kind::kRequest) || k > static_cast<std::uint8_t>(Kind::kBye)) {
    throw Error("MPI training: malformed message between ranks (kind " + std::to_string(k) + ")");
  }
  return static_cast<Kind>(k);
}

Bytes encode(Kind bare) { return Writer(bare).take(); }

Bytes encode(const Request& m) {
  Writer w(Kind::kRequest);
  w.put(m.threads);
  return w.take();
}

Request decode_request(std::span<const char> bytes) {
  Reader r(bytes, Kind::kRequest);
  Request m;
  m.threads = r.get<std::int32_t>();
  r.finish();
  return m;
}

Bytes encode(const Job& m) {
  Writer w(Kind::kJob);
  const TrialOptions& o = m.options;
  w.put(m.run);
  w.put(m.trial);
  w.put(o.scenario);
  w.put(o.seed);
  w.put(o.episodes);
  w.put(o.kernel);
  w.put(o.checkpoint);
  w.put(o.checkpoint_every);
  w.put(static_cast<std::uint8_t>(o.resume));
  w.put(static_cast<std::uint64_t>(o.limits.memory_bytes));
  w.put(o.limits.instructions);
  w.put(o.limits.seconds);
  return w.take();
}

Job decode_job(std::span<const char> bytes) {
  Reader r(bytes, Kind::kJob);
  Job m;
  TrialOptions& o = m.options;
  m.run = r.get<std::uint64_t>();
  m.trial = r.get<std::int32_t>();
  o.scenario = r.get_string();
  o.seed = r.get<std::uint64_t>();
  o.episodes = r.get<std::int64_t>();
  o.kernel = r.get_string();
  o.checkpoint = r.get_string();
  o.checkpoint_every = r.get<std::int64_t>();
  o.resume = r.get<std::uint8_t>() != 0;
  o.limits.memory_bytes = static_cast<std::size_t>(r.get<std::uint64_t>());
  o.limits.instructions = r.get<std::uint64_t>();
  o.limits.seconds = r.get<double>();
  r.finish();
  return m;
}

Bytes encode(const ProgressRows& m) {
  Writer w(Kind::kProgress);
  w.put(m.run);
  w.put(m.trial);
  w.put(m.first_episode);
  w.put(m.columns);
  w.put(m.rows);
  return w.take();
}

ProgressRows decode_progress(std::span<const char> bytes) {
  Reader r(bytes, Kind::kProgress);
  ProgressRows m;
  m.run = r.get<std::uint64_t>();
  m.trial = r.get<std::int32_t>();
  m.first_episode = r.get<std::int64_t>();
  m.columns = r.get<std::int32_t>();
  m.rows = r.get_doubles();
  r.finish();
  if (m.columns <= 0 || m.rows.size() % static_cast<std::size_t>(m.columns) != 0) {
    throw Error("MPI training: malformed message between ranks (rows do not fit " +
                std::to_string(m.columns) + " columns)");
  }
  return m;
}

Bytes encode(const Done& m) {
  Writer w(Kind::kDone);
  w.put(m.run);
  w.put(m.trial);
  w.put(static_cast<std::uint8_t>(m.outcome));
  w.put(m.message);
  w.put(m.seconds_sim);
  w.put(m.seconds_lua);
  w.put(m.seconds_learning);
  w.put(m.seconds_total);
  w.put(m.decisions);
  return w.take();
}

Done decode_done(std::span<const char> bytes) {
  Reader r(bytes, Kind::kDone);
  Done m;
  m.run = r.get<std::uint64_t>();
  m.trial = r.get<std::int32_t>();
  const auto outcome = r.get<std::uint8_t>();
  if (outcome < static_cast<std::uint8_t>(Outcome::kComplete) || outcome > static_cast<std::uint8_t>(Outcome::kError)) {
    throw Error("MPI training: malformed message between ranks (outcome " + std::to_string(outcome) + ")");
  }
  m.outcome = static_cast<Outcome>(outcome);
  m.message = r.get_string();
  m.seconds_sim = r.get<double>();
  m.seconds_lua = r.get<double>();
  m.seconds_learning = r.get<double>();
  m.seconds_total = r.get<double>();
  m.decisions = r.get<std::int64_t>();
  r.finish();
  return m;
}

}  // namespace fsrl::trainer::mpi
