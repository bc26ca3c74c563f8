#pragma once
/// @file
/// Loading and validating basis-function plugins (docs/plugin-abi.md).
///
/// Thread safety: a loaded BasisPlugin is immutable; evaluate() may be called from any number of
/// threads. load() and find() may be called from any thread.

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "fsrl/basis_abi.h"
#include "fsrl/staged_file.h"
#include "fsrl/export.h"

namespace fsrl {

class FSRL_API BasisPlugin {
 public:
  /// Loads the shared library at `path`, resolves FSRL_BASIS_ENTRY_SYMBOL and validates the
  /// descriptor (struct size, ABI major, name, version, functions) and the kernel itself with the
  /// paper's shape (sigma 0.5, width 3). The library stays loaded while the returned object (or
  /// any copy of the shared_ptr) lives.
  /// @throws Error naming the path and the failed check; the host is left as it was.
  static std::shared_ptr<const BasisPlugin> load(const std::string& path);

  /// Loads the *current content* of `path`: stages it (fsrl/staged_file.h: opened once, a
  /// regular file, not a symbolic link, at most 64 MiB, copied into this process's private
  /// folder), loads the copy and removes it. dlopen() caches libraries by path, so a plugin
  /// replaced on disk would otherwise keep running its old code; with this every call gets what
  /// the file holds now. path() still reports `path`. @throws Error as load() does.
  static std::shared_ptr<const BasisPlugin> load_fresh(const std::string& path);
  /// Loads a staged copy (the bytes a validator child checked). path() reports the original.
  static std::shared_ptr<const BasisPlugin> load_staged(const StagedFile& file);
  /// Largest plugin file load_fresh() accepts.
  static constexpr std::uint64_t kMaxFileBytes = std::uint64_t{64} << 20;

  /// Finds `libfsrl_basis_<kernel>.so` on search_path() and loads the first match.
  /// @throws Error listing the folders searched if none has it.
  static std::shared_ptr<const BasisPlugin> find(const std::string& kernel);
  /// The path find() would load. @throws Error as find() does.
  static std::string locate(const std::string& kernel);

  /// Folders searched by find(), in order: each entry of $FSRL_PLUGIN_PATH (colon-separated),
  /// then `fsrl/plugins` beside the runtime library (the install tree and the build tree share
  /// this layout).
  static std::vector<std::string> search_path();

  /// File name of the plugin for `kernel`: libfsrl_basis_<kernel>.so.
  static std::string file_name(const std::string& kernel);

  ~BasisPlugin();
  BasisPlugin(const BasisPlugin&) = delete;
  BasisPlugin& operator=(const BasisPlugin&) = delete;

  const std::string& name() const { return name_; }
  const std::string& version() const { return version_; }
  const std::string& path() const { return path_; }

  /// Support radius for `shape` in units of the centre spacing (INFINITY: full support).
  double support_radius(const fsrl_basis_shape& shape) const;

  /// Checks the kernel with `shape`: finite radius > 0 or infinite, k(0) = 1, 0 <= k <= 1,
  /// symmetric, k = 0 at and beyond the radius, k(0.5) > 0 so that every point between two
  /// centres is covered, evaluate() returning 0. @throws Error naming the failed rule.
  void validate_shape(const fsrl_basis_shape& shape) const;

  /// out[i] = k(x[i]). Real-time safe if the plugin honours the ABI contract. Returns the
  /// plugin's status (0 = success).
  int evaluate(const fsrl_basis_shape& shape, const double* x, double* out, std::size_t n) const {
    return api_->evaluate(&shape, x, out, n);
  }

 private:
  BasisPlugin(void* handle, const fsrl_basis_plugin* api, std::string path);
  static std::shared_ptr<const BasisPlugin> load_as(const std::string& file,
                                                    const std::string& reported_path);

  void* handle_;
  const fsrl_basis_plugin* api_;
  std::string path_;
  std::string name_;
  std::string version_;
};

}  // namespace fsrl
