#pragma once
/// @file
/// A file that arrived from elsewhere, copied once into this process's private folder, so that
/// what is checked is exactly what is loaded: the original path is opened once (a regular file,
/// symbolic links not followed, at most a size limit) and never read again. Every check (the
/// validator child) and every load (libhdf5, dlopen) uses copy_path().
///
/// The private folder is made on first use by mkdtemp under $TMPDIR (or /tmp): mode 0700, a name
/// nobody can predict or plant beforehand; copies are created exclusively (O_EXCL, O_NOFOLLOW)
/// and removed when the last StagedFile referring to them goes; the folder is removed at exit.
///
/// Thread safety: copy() may be called from any thread; a StagedFile is immutable.

#include <cstdint>
#include <memory>
#include <string>
#include "fsrl/export.h"

namespace fsrl {

/// Reads a small file that arrived from elsewhere into memory, once: a regular file (no FIFO or
/// device that could block or stream forever) of at most `max_bytes`; a symbolic link is refused
/// unless `follow_links`. Returns false with the reason in `why` ("the path holds a NUL byte",
/// "is a symbolic link", "not a
/// regular file", "N bytes, more than the limit of 4 MiB", "it changed while being read", or the
/// system's error); the caller names the file. Never throws for bad input.
FSRL_API bool read_bounded_file(const std::string& path, std::uint64_t max_bytes, bool follow_links,
                                std::string& text, std::string& why);

class FSRL_API StagedFile {
 public:
  /// Copies `path`. @throws Error naming `path` (not a regular file, a symbolic link, too large,
  /// unreadable, or the private folder cannot be made).
  static std::shared_ptr<const StagedFile> copy(const std::string& path, std::uint64_t max_bytes);
  /// The private folder copies go to (made on first use). @throws Error if it cannot be made.
  static const std::string& private_folder();

  ~StagedFile();
  StagedFile(const StagedFile&) = delete;
  StagedFile& operator=(const StagedFile&) = delete;

  const std::string& path() const { return path_; }  ///< the original, for messages
  const std::string& copy_path() const { return copy_; }
  std::uint64_t size() const { return size_; }

 private:
  StagedFile(std::string path, std::string copy, std::uint64_t size)
      : path_(std::move(path)), copy_(std::move(copy)), size_(size) {}
  std::string path_, copy_;
  std::uint64_t size_;
};

}  // namespace fsrl
