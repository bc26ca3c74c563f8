/* The smallest C use of the runtime. Usage: fsrl_example_c MODEL.h5 */
#include <stdio.h>

#include "fsrl/fsrl.h"

int main(int argc, char** argv) {
  if (argc != 2) {
    fprintf(stderr, "usage: %s MODEL.h5\n", argv[0]);
    return 2;
  }
  char error[1024];
  fsrl_policy* policy = fsrl_policy_load(argv[1], NULL, error, sizeof error);
  if (policy == NULL) {
    fprintf(stderr, "error: %s\n", error);
    return 1;
  }
  fsrl_workspace* ws = fsrl_workspace_create(policy);
  const double state[] = {400.0, 10.0, -20.0, 1.0}; /* rho, gamma, phi, phaseType */
  int32_t actions[64]; /* at most 64 agents in a model file */
  const size_t agents = fsrl_policy_num_agents(policy);
  const int status = fsrl_decide(policy, ws, state, 4, actions, agents);
  if (status != FSRL_OK) {
    fprintf(stderr, "decide: %s\n", fsrl_status_string(status));
  } else {
    for (size_t k = 0; k < agents; ++k) {
      printf("agent %zu: action %d, first output %g\n", k, (int)actions[k],
             fsrl_policy_action_value(policy, k, (size_t)actions[k], 0));
    }
  }
  fsrl_workspace_free(ws);
  fsrl_policy_free(policy);
  return status == FSRL_OK ? 0 : 1;
}
