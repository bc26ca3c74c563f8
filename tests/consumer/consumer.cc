// Links only fsrl::runtime from an installed prefix and decides once.
#include <cstdio>

#include "fsrl/policy.h"

int main(int argc, char** argv) {
  if (argc != 2) return 2;
  const auto policy = fsrl::Policy::load(argv[1]);
  fsrl::Workspace ws(*policy);
  const double state[] = {250.0, 0.0, 0.0, 0.0};
  if (fsrl::decide(*policy, state, ws) != fsrl::DecideStatus::kOk) return 1;
  std::printf("consumer decided vx action %d with kernel %s\n", ws.actions()[0],
              policy->plugin().name().c_str());
  return 0;
}
