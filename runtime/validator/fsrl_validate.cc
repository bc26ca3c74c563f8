// fsrl-validate: the child process of check_isolated(). Reads and validates a model file and/or
// loads and self-tests a basis plugin, under an address-space cap, and prints the first error.
// Exit code 0: valid; 1: invalid (message on stdout); 2: usage. A crash or hang is seen by the
// parent as such. Not meant to be run by hand, but harmless to.
#include <sys/resource.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include "fsrl/error.h"
#include "fsrl/model_file.h"
#include "fsrl/policy.h"

int main(int argc, char** argv) {
  std::string model, plugin;
  bool mismatch = false;
  unsigned long long memory = 0;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--model" && i + 1 < argc) {
      model = argv[++i];
    } else if (a == "--plugin" && i + 1 < argc) {
      plugin = argv[++i];
    } else if (a == "--memory-limit" && i + 1 < argc) {
      memory = std::strtoull(argv[++i], nullptr, 10);
    } else if (a == "--allow-kernel-mismatch") {
      mismatch = true;
    } else {
      std::printf("usage: fsrl-validate [--model FILE] [--plugin FILE] [--memory-limit BYTES] "
                  "[--allow-kernel-mismatch]\n");
      return 2;
    }
  }
  const rlimit no_core{0, 0};
  setrlimit(RLIMIT_CORE, &no_core);
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
  // Sanitizers reserve terabytes of shadow address space: an address-space cap would stop them.
  memory = 0;
#endif
  if (memory > 0) {
    const rlimit cap{memory, memory};
    setrlimit(RLIMIT_AS, &cap);
  }
  try {
    if (!model.empty() && !plugin.empty()) {
      fsrl::Model m = fsrl::read_model_file(model);
      fsrl::Policy::Options options;
      options.allow_kernel_mismatch = mismatch;
      try {
        fsrl::Policy::create(std::move(m), fsrl::BasisPlugin::load(plugin), options);
      } catch (const fsrl::Error& e) {
        throw fsrl::Error(model + ": " + e.what());
      }
    } else if (!model.empty()) {
      fsrl::read_model_file(model);
    } else if (!plugin.empty()) {
      fsrl::BasisPlugin::load(plugin);
    }
  } catch (const std::exception& e) {
    std::printf("%s\n", e.what());
    return 1;
  }
  return 0;
}
