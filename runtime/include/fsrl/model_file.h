#pragma once
/// @file
/// Reading and writing model files (HDF5, format v1, docs/model-format.md).
///
/// Thread safety: both functions may be called from any thread; HDF5 calls are serialised
/// internally. Neither is real-time safe (they allocate and do I/O): never call them on a
/// decision path.

#include <cstdint>
#include <string>

#include "fsrl/model.h"
#include "fsrl/export.h"

namespace fsrl {

/// Largest model file accepted for deployment (untrusted_load.h) and signed loading.
inline constexpr std::uint64_t kMaxModelFileBytes = std::uint64_t{2} << 30;

/// Reads and fully validates a model file. Every object, attribute, type, shape and value is
/// checked; unknown objects, links other than hard links, external storage, virtual datasets,
/// filters and variable-length types are refused.
/// @throws Error whose message starts with the path and names the offending field.
FSRL_API Model read_model_file(const std::string& path);

/// Validates `model`, then writes it atomically: a temporary file in the same folder, fsync,
/// rename over `path`, fsync of the folder. On failure `path` is untouched and no temporary
/// file is left behind.
/// @throws Error
FSRL_API void write_model_file(const std::string& path, const Model& model);

}  // namespace fsrl
