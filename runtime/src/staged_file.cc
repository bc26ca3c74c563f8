#include "fsrl/staged_file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>

#include "fsrl/error.h"
#include "fsrl/text.h"

namespace fsrl {
namespace {

// "4 MiB" for whole MiB, else "4096 bytes".
std::string limit_text(std::uint64_t bytes) {
  if (bytes >= (1u << 20) && bytes % (1u << 20) == 0) return std::to_string(bytes >> 20) + " MiB";
  return std::to_string(bytes) + " bytes";
}

}  // namespace

bool read_bounded_file(const std::string& path, std::uint64_t max_bytes, bool follow_links,
                       std::string& text, std::string& why) {
  text.clear();
  why.clear();
  if (path.find('\0') != std::string::npos) {
    why = "the path holds a NUL byte";
    return false;
  }
  const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC | (follow_links ? 0 : O_NOFOLLOW));
  if (fd < 0) {
    why = errno == ELOOP && !follow_links ? "is a symbolic link" : std::strerror(errno);
    return false;
  }
  struct stat st {};
  if (::fstat(fd, &st) != 0) {
    why = std::strerror(errno);
  } else if (!S_ISREG(st.st_mode)) {
    why = "not a regular file";
  } else if (static_cast<std::uint64_t>(st.st_size) > max_bytes) {
    why = std::to_string(st.st_size) + " bytes, more than the limit of " + limit_text(max_bytes);
  } else {
    text.resize(static_cast<std::size_t>(st.st_size) + 1);  // one more: a file that grew
    std::size_t got = 0;
    while (got < text.size()) {
      const ssize_t r = ::read(fd, text.data() + got, text.size() - got);
      if (r < 0 && errno == EINTR) continue;
      if (r < 0) why = std::strerror(errno);
      if (r <= 0) break;
      got += static_cast<std::size_t>(r);
    }
    if (why.empty() && got > static_cast<std::size_t>(st.st_size)) why = "it changed while being read";
    text.resize(got);
  }
  ::close(fd);
  if (!why.empty()) text.clear();
  return why.empty();
}

const std::string& StagedFile::private_folder() {
  static const std::string folder = [] {
    const char* tmp = std::getenv("TMPDIR");
    std::string pattern = std::string(tmp && *tmp ? tmp : "/tmp") + "/fsrl-staged-XXXXXX";
    if (::mkdtemp(pattern.data()) == nullptr) {
      throw Error("cannot make a private folder for staged files (" + escape_text(pattern) +
                  "): " + std::strerror(errno));
    }
    static std::string made = pattern;
    std::atexit([] { ::rmdir(made.c_str()); });
    return pattern;
  }();
  return folder;
}

std::shared_ptr<const StagedFile> StagedFile::copy(const std::string& path, std::uint64_t max_bytes) {
  const std::string where = "'" + escape_text(path) + "'";
  if (path.find('\0') != std::string::npos) throw Error(where + ": the path holds a NUL byte");
  static std::atomic<unsigned long> counter{0};
  const std::string to = private_folder() + "/" + std::to_string(counter++) + "-" +
                         std::filesystem::path(path).filename().string().substr(0, 64);
  const int in = ::open(path.c_str(), O_RDONLY | O_NOFOLLOW | O_NONBLOCK | O_CLOEXEC);
  if (in < 0) {
    throw Error(where + (errno == ELOOP ? ": is a symbolic link (deploy the file itself)"
                                        : ": cannot open: " + std::string(std::strerror(errno))));
  }
  struct stat st {};
  std::string error;
  if (::fstat(in, &st) != 0) {
    error = std::strerror(errno);
  } else if (!S_ISREG(st.st_mode)) {
    error = "not a regular file";
  } else if (static_cast<std::uint64_t>(st.st_size) > max_bytes) {
    error = std::to_string(st.st_size) + " bytes, more than the limit of " + limit_text(max_bytes);
  }
  const int out =
      error.empty() ? ::open(to.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0600) : -1;
  if (error.empty() && out < 0) error = std::string("cannot make a private copy: ") + std::strerror(errno);
  char buf[1 << 16];
  std::uint64_t total = 0;
  while (error.empty()) {
    const ssize_t n = ::read(in, buf, sizeof buf);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) error = std::string("cannot read: ") + std::strerror(errno);
    if (n <= 0) break;
    total += static_cast<std::uint64_t>(n);
    if (total > max_bytes) error = "grew past the limit of " + std::to_string(max_bytes >> 20) + " MiB while being copied";
    for (ssize_t done = 0; error.empty() && done < n;) {
      const ssize_t w = ::write(out, buf + done, static_cast<std::size_t>(n - done));
      if (w < 0 && errno == EINTR) continue;
      if (w < 0) error = std::string("cannot write the private copy: ") + std::strerror(errno);
      done += w > 0 ? w : 0;
    }
  }
  ::close(in);
  if (out >= 0 && ::close(out) != 0 && error.empty()) error = "cannot write the private copy";
  if (!error.empty()) {
    if (out >= 0) ::unlink(to.c_str());
    throw Error(where + ": " + error);
  }
  return std::shared_ptr<const StagedFile>(new StagedFile(path, to, total));
}

StagedFile::~StagedFile() { ::unlink(copy_.c_str()); }

}  // namespace fsrl
