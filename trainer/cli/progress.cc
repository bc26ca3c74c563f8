#include "progress.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace fsrl::trainer::cli {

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
    t.start = std::chrono::steady_clock::now();
  }
  t.epsilon = row[2];
  t.recent.push_back(row);
  if (t.recent.size() > 100) t.recent.pop_front();
  if (!quiet_ && !tty_) {
    const std::int64_t decile = t.done * 10 / episodes_;
    if (decile != t.last_printed_decile) {
      t.last_printed_decile = decile;
      std::fprintf(stderr, "%s\n", line(trial).c_str());
    }
  }
}

std::string Progress::line(int index) const {
  const Trial& t = trials_[static_cast<std::size_t>(index)];
  const double frac = static_cast<double>(t.done) / static_cast<double>(episodes_);
  const int width = 24, filled = static_cast<int>(frac * width);
  std::string bar(static_cast<std::size_t>(filled), '#');
  bar.resize(width, '.');
  double rate = 0;
  if (t.first >= 0) {
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t.start).count();
    rate = s > 0 ? static_cast<double>(t.done - t.first) / s : 0;
  }
  const double eta = rate > 0 ? std::min(3.6e5, static_cast<double>(episodes_ - t.done) / rate) : 0;
  char buf[512];
  char eta_text[16] = " --:--";
  if (rate > 0) {
    std::snprintf(eta_text, sizeof eta_text, "%3d:%02d", static_cast<int>(eta) / 60,
                  static_cast<int>(eta) % 60);
  }
  int n = std::snprintf(buf, sizeof buf, "trial %2d [%s] %5lld/%lld %6.1f ep/s ETA %s eps %.3f",
                        index + 1, bar.c_str(), static_cast<long long>(t.done),
                        static_cast<long long>(episodes_), rate, eta_text, t.epsilon);
  for (const int c : shown_) {
    double sum = 0;
    for (const auto& r : t.recent) sum += r[static_cast<std::size_t>(c)];
    const double mean = t.recent.empty() ? NAN : sum / static_cast<double>(t.recent.size());
    n += std::snprintf(buf + n, sizeof buf - static_cast<std::size_t>(n), "  %s %.3f",
                       columns_[static_cast<std::size_t>(c)].c_str(), mean);
  }
  return buf;
}

void Progress::draw(bool final) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (quiet_ || !tty_) return;
  if (drawn_lines_ > 0) std::fprintf(stderr, "\033[%dA", drawn_lines_);
  drawn_lines_ = 0;
  for (std::size_t t = 0; t < trials_.size(); ++t) {
    std::fprintf(stderr, "\033[2K%s\n", line(static_cast<int>(t)).c_str());
    ++drawn_lines_;
  }
  if (final) drawn_lines_ = 0;
  std::fflush(stderr);
}

}  // namespace fsrl::trainer::cli
