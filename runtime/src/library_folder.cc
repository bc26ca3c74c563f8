#include "library_folder.h"

#include <dlfcn.h>

#include <filesystem>

namespace fsrl {

std::string runtime_library_folder() {
  Dl_info info;
  if (dladdr(reinterpret_cast<void*>(&runtime_library_folder), &info) == 0 ||
      info.dli_fname == nullptr) {
    return {};
  }
  return std::filesystem::path(info.dli_fname).parent_path().string();
}

}  // namespace fsrl
