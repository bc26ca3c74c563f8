#include "progress.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace fsrl::trainer::cli {
namespace {

using Clock = std::chrono::steady_clock;

// A rate is shown once this much time has passed since its first episode.
constexpr double kRateAfterSeconds = 1.0;

std::string bar(double fraction) {
  const int width = 24, filled = static_cast<int>(std::clamp(fraction, 0.0, 1.0) * width);
  std::string b(static_cast<std::size_t>(filled), '#');
  b.resize(width, '.');
  return b;
}

// "m:ss" for a rate > 0, else "--:--".
std::string eta(double remaining, double rate) {
  char text[16] = " --:--";
  if (rate > 0) {
    const double s = std::min(3.6e5, remaining / rate);
    std::snprintf(text, sizeof text, "%3d:%02d", static_cast<int>(s) / 60, static_cast<int>(s) % 60);
  }
  return text;
}

}  // namespace

Progress::Progress(int trials, std::int64_t episodes, std::vector<std::string> columns,
                   std::vector<std::string> shown, bool quiet)
    : trials_(static_cast<std::size_t>(trials)), episodes_(episodes), columns_(std::move(columns)),
      quiet_(quiet), tty_(::isatty(STDERR_FILENO) != 0) {
  for (const auto& s : shown) {
    for (std::size_t i = 0; i < columns_.size(); ++i) {
      if (columns_[i] == s) shown_.push_back(static_cast<int>(i));
    }
  }
}

void Progress::episode(int trial, std::int64_t episode, const std::vector<double>& row) {
  std::lock_guard<std::mutex> lock(mutex_);
  Trial& t = trials_[static_cast<std::size_t>(trial)];
  t.done = episode + 1;
  if (t.first < 0) {  // the rate counts from the first episode reported
    t.first = t.done;
    t.start = Clock::now();
  }
  t.epsilon = row[2];
  t.recent.push_back(row);
  if (t.recent.size() > 100) t.recent.pop_front();
  if (!quiet_ && !tty_) {
    const std::int64_t decile = t.done * 10 / episodes_;
    if (decile != t.last_printed_decile) {
      t.last_printed_decile = decile;
      std::fprintf(stderr, "%s\n", line(trial).c_str());
      if (t.done == episodes_) std::fprintf(stderr, "%s\n", overall().c_str());
    }
  }
}

std::string Progress::line(int index) const {
  const Trial& t = trials_[static_cast<std::size_t>(index)];
  double rate = 0;
  if (t.first >= 0) {
    const double s = std::chrono::duration<double>(Clock::now() - t.start).count();
    if (s >= kRateAfterSeconds || t.done == episodes_) rate = s > 0 ? static_cast<double>(t.done - t.first) / s : 0;
  }
  char buf[512];
  int n = std::snprintf(buf, sizeof buf, "trial %2d [%s] %5lld/%lld %6.1f ep/s ETA %s eps %.3f", index + 1,
                        bar(static_cast<double>(t.done) / static_cast<double>(episodes_)).c_str(),
                        static_cast<long long>(t.done), static_cast<long long>(episodes_), rate,
                        eta(static_cast<double>(episodes_ - t.done), rate).c_str(), t.epsilon);
  for (const int c : shown_) {
    double sum = 0;
    for (const auto& r : t.recent) sum += r[static_cast<std::size_t>(c)];
    const double mean = t.recent.empty() ? NAN : sum / static_cast<double>(t.recent.size());
    n += std::snprintf(buf + n, sizeof buf - static_cast<std::size_t>(n), "  %s %.3f",
                       columns_[static_cast<std::size_t>(c)].c_str(), mean);
  }
  return buf;
}

std::string Progress::overall() const {
  std::int64_t done = 0, counted = 0;
  int ended = 0, running_now = 0;
  for (const Trial& t : trials_) {
    done += t.done;
    if (t.first >= 0) counted += t.done - t.first;
    ended += t.done == episodes_;
    running_now += running(t);
  }
  const std::int64_t total = episodes_ * static_cast<std::int64_t>(trials_.size());
  const double s = std::chrono::duration<double>(Clock::now() - start_).count();
  const double rate = s >= kRateAfterSeconds ? static_cast<double>(counted) / s : 0;
  char buf[256];
  std::snprintf(buf, sizeof buf, "all      [%s] %d/%zu trials done, %d running, %lld/%lld episodes %7.1f ep/s ETA %s",
                bar(static_cast<double>(done) / static_cast<double>(total)).c_str(), ended, trials_.size(),
                running_now, static_cast<long long>(done), static_cast<long long>(total), rate,
                eta(static_cast<double>(total - done), rate).c_str());
  return buf;
}

void Progress::draw(bool final) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (quiet_ || !tty_) return;
  if (drawn_lines_ > 0) std::fprintf(stderr, "\033[%dA", drawn_lines_);
  drawn_lines_ = 0;
  for (std::size_t t = 0; t < trials_.size(); ++t) {  // ended since the last draw: stays above
    if (trials_[t].done == episodes_ && !trials_[t].final_line_shown) {
      trials_[t].final_line_shown = true;
      std::fprintf(stderr, "\033[2K%s\n", line(static_cast<int>(t)).c_str());
    }
  }
  for (std::size_t t = 0; t < trials_.size(); ++t) {
    if (!running(trials_[t])) continue;
    std::fprintf(stderr, "\033[2K%s\n", line(static_cast<int>(t)).c_str());
    ++drawn_lines_;
  }
  std::fprintf(stderr, "\033[2K%s\n", overall().c_str());
  ++drawn_lines_;
  if (final) drawn_lines_ = 0;
  std::fflush(stderr);
}

}  // namespace fsrl::trainer::cli
