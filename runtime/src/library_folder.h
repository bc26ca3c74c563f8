#pragma once
// The folder holding libfsrl_runtime.so (internal). Plugins (fsrl/plugins) and the validator
// (fsrl/fsrl-validate) are found relative to it, in the build tree and the install tree alike.

#include <string>

namespace fsrl {

// Empty if the loader cannot tell (then only environment variables point the way).
std::string runtime_library_folder();

}  // namespace fsrl
