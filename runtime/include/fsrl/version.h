#pragma once
/// @file
/// The version of fsrl, from the one place it is set (the top-level CMakeLists.txt's project
/// version): the runtime library, the three commands (`--version`), Python (`fsrl.__version__`)
/// and the provenance of every trained model say the same. Thread safety: any thread.

#include "fsrl/export.h"

namespace fsrl {

/// "MAJOR.MINOR.PATCH" of the runtime library in use (the C API's fsrl_version()).
FSRL_API const char* version();

}  // namespace fsrl
