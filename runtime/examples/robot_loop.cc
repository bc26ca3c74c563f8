// A robot's control loop in C++: the deployer serves a model and swaps in the ones dropped into
// a folder while a 100 Hz loop decides. Usage: fsrl_robot_loop_cpp MODEL.h5 MODELS_DIR [SECONDS]
//
// Before the loop, everything that allocates or may block: loading (the deployer validates the
// model and its plugin in a child process), the reader, mlockall so that no page of the loop
// faults. In the loop: decide through the reader (no allocation, no lock, never blocked by a
// swap); a model dropped into MODELS_DIR is validated off the loop and served from the next
// decision on, which the decision's version shows. Printing is not real-time: a robot would
// hand the actions to its walk engine instead, and report a version change from another thread.
#include <sys/mman.h>
#include <time.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "fsrl/deployer.h"
#include "fsrl/error.h"

namespace {

constexpr long kPeriodNs = 10'000'000;  // 100 Hz

// Stands in for the robot's perception: rho [mm], gamma [deg], phi [deg], phaseType.
void sense(long tick, double* state) {
  state[0] = 400.0 - static_cast<double>(tick % 300);
  state[1] = 10.0;
  state[2] = -20.0;
  state[3] = static_cast<double>((tick / 26) % 2);  // a half-step is about 26 ticks
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 3 && argc != 4) {
    std::fprintf(stderr, "usage: %s MODEL.h5 MODELS_DIR [SECONDS]\n", argv[0]);
    return 2;
  }
  const double seconds = argc == 4 ? std::atof(argv[3]) : 5.0;
  try {
    fsrl::DeployerOptions options;
    options.models_dir = argv[2];
    options.log = [](fsrl::LogLevel, const std::string& line) { std::fprintf(stderr, "deployer: %s\n", line.c_str()); };
    fsrl::Deployer deployer(argv[1], options);
    fsrl::PolicySlot::Reader reader = deployer.slot().reader();
    if (mlockall(MCL_CURRENT | MCL_FUTURE) != 0) {
      std::fprintf(stderr, "warning: mlockall: %s (the loop may page-fault)\n", std::strerror(errno));
    }
    double state[4];
    std::uint64_t served = 0;
    long decided = 0;
    timespec next{};
    clock_gettime(CLOCK_MONOTONIC, &next);
    const long ticks = static_cast<long>(seconds * 1e9 / kPeriodNs);
    for (long tick = 0; tick < ticks; ++tick) {
      sense(tick, state);
      double vx = 0;
      std::uint64_t version = 0;
      const fsrl::DecideStatus st = deployer.slot().decide(
          reader, state, [&](const fsrl::Policy& policy, const fsrl::Workspace& ws, std::uint64_t v) {
            vx = policy.action_value(0, static_cast<std::size_t>(ws.actions()[0]), 0);
            version = v;
          });
      if (st != fsrl::DecideStatus::kOk) {
        std::fprintf(stderr, "decide: %s\n", fsrl::to_string(st));  // a robot would hold its last command
      } else {
        ++decided;
        if (version != served) {
          std::printf("tick %ld: deciding with model version %llu (vx %g)\n", tick,
                      static_cast<unsigned long long>(version), vx);
          std::fflush(stdout);
          served = version;
        }
      }
      next.tv_nsec += kPeriodNs;
      if (next.tv_nsec >= 1'000'000'000) {
        next.tv_nsec -= 1'000'000'000;
        ++next.tv_sec;
      }
      clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &next, nullptr);
    }
    std::printf("%ld decisions in %ld ticks; last version %llu\n", decided, ticks,
                static_cast<unsigned long long>(served));
  } catch (const fsrl::Error& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
  return 0;
}
