#include "trial_messages.h"

#include <cstring>
#include <type_traits>

#include "fsrl/error.h"

namespace fsrl::trainer::mpi {
namespace {

// Longest string or row block a message may carry: far beyond paths and error texts, far below
// what would exhaust memory.
constexpr std::uint64_t kMaxLength = std::uint64_t{64} << 20;

// Each message's fields, listed once: the Writer reads them, the Reader fills them.
class Writer {
 public:
  explicit Writer(Kind k) {
    bytes_.reserve(256);
    (*this)(static_cast<std::uint8_t>(k));
  }
  template <class T>
  void operator()(const T& v) {
    static_assert(std::is_trivially_copyable_v<T> && !std::is_same_v<T, bool>);
    append(&v, sizeof v);
  }
  void operator()(const bool& v) { (*this)(static_cast<std::uint8_t>(v)); }
  void operator()(const std::string& s) {
    (*this)(static_cast<std::uint64_t>(s.size()));
    append(s.data(), s.size());
  }
  void operator()(const std::vector<double>& v) {
    (*this)(static_cast<std::uint64_t>(v.size()));
    append(v.data(), v.size() * sizeof(double));
  }
  void operator()(const std::vector<std::string>& v) {
    (*this)(static_cast<std::uint64_t>(v.size()));
    for (const std::string& s : v) (*this)(s);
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
  void operator()(T& v) {
    static_assert(std::is_trivially_copyable_v<T> && !std::is_same_v<T, bool>);
    need(sizeof(T));
    std::memcpy(&v, bytes_.data() + at_, sizeof v);
    at_ += sizeof v;
  }
  void operator()(bool& v) {
    std::uint8_t b = 0;
    (*this)(b);
    v = b != 0;
  }
  void operator()(std::string& s) {
    const std::uint64_t n = length(1);
    s.assign(bytes_.data() + at_, n);
    at_ += n;
  }
  void operator()(std::vector<double>& v) {
    const std::uint64_t n = length(sizeof(double));
    v.resize(n);
    if (n > 0) std::memcpy(v.data(), bytes_.data() + at_, n * sizeof(double));
    at_ += n * sizeof(double);
  }
  void operator()(std::vector<std::string>& v) {
    const std::uint64_t n = length(sizeof(std::uint64_t));  // each string at least its length
    v.resize(n);
    for (std::string& s : v) (*this)(s);
  }
  void finish() const {
    if (at_ != bytes_.size()) fail("trailing bytes");
  }
  [[noreturn]] static void fail(const std::string& what) {
    throw Error("MPI training: malformed message between ranks (" + what + ")");
  }

 private:
  std::uint64_t length(std::size_t unit) {
    std::uint64_t n = 0;
    (*this)(n);
    if (n > kMaxLength) fail("a length of " + std::to_string(n));
    need(n * unit);
    return n;
  }
  void need(std::uint64_t n) const {
    if (bytes_.size() - at_ < n) fail("a truncated message");
  }
  std::span<const char> bytes_;
  std::size_t at_ = 0;
};

template <class IO, class M>
void fields(IO& io, M& m) requires std::is_same_v<std::remove_const_t<M>, Request> {
  io(m.threads);
}

template <class IO, class M>
void fields(IO& io, M& m) requires std::is_same_v<std::remove_const_t<M>, Job> {
  auto& o = m.options;
  io(m.run);
  io(m.trial);
  io(o.scenario);
  io(o.seed);
  io(o.episodes);
  io(o.kernel);
  io(o.checkpoint);
  io(o.checkpoint_every);
  io(o.models_every);
  io(o.models_prefix);
  io(o.progress_csv);
  io(o.overrides);
  io(o.scenario_hash);
  io(o.resume);
  io(o.limits.memory_bytes);
  io(o.limits.instructions);
  io(o.limits.seconds);
}

template <class IO, class M>
void fields(IO& io, M& m) requires std::is_same_v<std::remove_const_t<M>, ProgressRows> {
  io(m.run);
  io(m.trial);
  io(m.first_episode);
  io(m.columns);
  io(m.rows);
}

template <class IO, class M>
void fields(IO& io, M& m) requires std::is_same_v<std::remove_const_t<M>, Done> {
  io(m.run);
  io(m.trial);
  io(m.outcome);
  io(m.message);
  io(m.seconds_sim);
  io(m.seconds_lua);
  io(m.seconds_learning);
  io(m.seconds_total);
  io(m.decisions);
}

template <class M>
Bytes write(Kind kind, const M& m) {
  Writer w(kind);
  fields(w, m);
  return w.take();
}

template <class M>
M read(std::span<const char> bytes, Kind kind) {
  Reader r(bytes, kind);
  M m;
  fields(r, m);
  r.finish();
  return m;
}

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
Bytes encode(const Request& m) { return write(Kind::kRequest, m); }
Bytes encode(const Job& m) { return write(Kind::kJob, m); }
Bytes encode(const ProgressRows& m) { return write(Kind::kProgress, m); }
Bytes encode(const Done& m) { return write(Kind::kDone, m); }

Request decode_request(std::span<const char> bytes) { return read<Request>(bytes, Kind::kRequest); }
Job decode_job(std::span<const char> bytes) { return read<Job>(bytes, Kind::kJob); }

ProgressRows decode_progress(std::span<const char> bytes) {
  ProgressRows m = read<ProgressRows>(bytes, Kind::kProgress);
  if (m.columns <= 0 || m.rows.size() % static_cast<std::size_t>(m.columns) != 0) {
    Reader::fail("rows do not fit " + std::to_string(m.columns) + " columns");
  }
  return m;
}

Done decode_done(std::span<const char> bytes) {
  Done m = read<Done>(bytes, Kind::kDone);
  const auto outcome = static_cast<std::uint8_t>(m.outcome);
  if (outcome < static_cast<std::uint8_t>(Outcome::kComplete) || outcome > static_cast<std::uint8_t>(Outcome::kDiverged)) {
    Reader::fail("outcome " + std::to_string(outcome));
  }
  return m;
}

}  // namespace fsrl::trainer::mpi
