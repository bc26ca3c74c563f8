// The smallest C++ use of the runtime: load a model, make a workspace, decide in a loop.
// Usage: fsrl_example_cpp MODEL.h5
#include <cstdio>

#include "fsrl/error.h"
#include "fsrl/policy.h"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s MODEL.h5\n", argv[0]);
    return 2;
  }
  try {
    // Loading validates the file and the plugin; do it once, off the control loop.
    const auto policy = fsrl::Policy::load(argv[1]);
    fsrl::Workspace ws(*policy);  // one per thread that decides
    // The paper's state: rho [mm], gamma [deg], phi [deg], phaseType.
    const double state[] = {400.0, 10.0, -20.0, 1.0};
    if (const auto st = fsrl::decide(*policy, state, ws); st != fsrl::DecideStatus::kOk) {
      std::fprintf(stderr, "decide: %s\n", fsrl::to_string(st));
      return 1;
    }
    std::printf("kernel %s\n", policy->plugin().name().c_str());  // the plugin found for the model
    for (std::size_t k = 0; k < policy->num_agents(); ++k) {
      const auto& agent = policy->model().agents[k];
      std::printf("%s:", agent.name.c_str());
      for (std::size_t p = 0; p < agent.num_outputs(); ++p) {
        std::printf(" %s=%g %s", agent.outputs[p].c_str(),
                    policy->action_value(k, static_cast<std::size_t>(ws.actions()[k]), p),
                    agent.output_units[p].c_str());
      }
      std::printf("\n");
    }
  } catch (const fsrl::Error& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
  return 0;
}
