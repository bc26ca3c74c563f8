// fsrl-validate: the child process of check_isolated(). Reads and validates a model file and/or
// loads and self-tests a basis plugin, under an address-space cap. The verdict goes to the
// verdict file descriptor only, as one line: "ok TOKEN" or "invalid TOKEN MESSAGE"; exit code 0
// or 1 agrees with it (2: usage). Nothing else counts: a plugin that exits early, prints, or
// crashes leaves no verdict, which the parent refuses. Not meant to be run by hand, but
// harmless to (without --verdict-fd the verdict goes to stdout).
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <string>

#include "fsrl/error.h"
#include "fsrl/model_file.h"
#include "fsrl/policy.h"

namespace {

void verdict(int fd, const std::string& line) {
  for (std::size_t done = 0; done < line.size();) {
    const ssize_t n = ::write(fd, line.data() + done, line.size() - done);
    if (n <= 0) return;
    done += static_cast<std::size_t>(n);
  }
}

}  // namespace

int main(int argc, char** argv) {
  std::string model, plugin, token = "-";
  int verdict_fd = 1;
  bool mismatch = false;
  unsigned long long memory = 0;
  std::size_t max_cost = fsrl::Policy::Options{}.max_decision_cost;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--model" && i + 1 < argc) {
      model = argv[++i];
    } else if (a == "--plugin" && i + 1 < argc) {
      plugin = argv[++i];
    } else if (a == "--memory-limit" && i + 1 < argc) {
      memory = std::strtoull(argv[++i], nullptr, 10);
    } else if (a == "--max-decision-cost" && i + 1 < argc) {
      // Saturates on a 32-bit size_t (i686).
      max_cost = static_cast<std::size_t>(std::min<unsigned long long>(
          std::strtoull(argv[++i], nullptr, 10), std::numeric_limits<std::size_t>::max()));
    } else if (a == "--verdict-fd" && i + 1 < argc) {
      verdict_fd = std::atoi(argv[++i]);
    } else if (a == "--token" && i + 1 < argc) {
      token = argv[++i];
    } else if (a == "--allow-kernel-mismatch") {
      mismatch = true;
    } else {
      std::printf("usage: fsrl-validate [--model FILE] [--plugin FILE] [--memory-limit BYTES] "
                  "[--verdict-fd FD --token TOKEN] [--max-decision-cost N] [--allow-kernel-mismatch]\n");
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
    // A limit a 32-bit rlim_t cannot hold is no limit (the address space is smaller).
    const rlim_t bytes = memory > std::numeric_limits<rlim_t>::max() ? RLIM_INFINITY
                                                                    : static_cast<rlim_t>(memory);
    const rlimit cap{bytes, bytes};
    setrlimit(RLIMIT_AS, &cap);
  }
  try {
    if (!model.empty() && !plugin.empty()) {
      fsrl::Model m = fsrl::read_model_file(model);
      fsrl::Policy::Options options;
      options.allow_kernel_mismatch = mismatch;
      options.max_decision_cost = max_cost;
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
    verdict(verdict_fd, "invalid " + token + " " + e.what() + "\n");
    return 1;
  }
  verdict(verdict_fd, "ok " + token + "\n");
  return 0;
}
