/* fsrl runtime C API, for robot code that is not C++. See runtime/examples/decide_example.c.
 *
 * Thread safety: a policy is immutable; several threads may call fsrl_decide on one policy at
 * once, each with its own workspace.
 * Real-time safety: fsrl_decide and the accessors allocate nothing, lock nothing and do no I/O.
 * Loading, creating and freeing are not real-time safe. No function lets an exception escape. */
#ifndef FSRL_FSRL_H_
#define FSRL_FSRL_H_

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef struct fsrl_policy fsrl_policy;       /* an immutable loaded policy */
typedef struct fsrl_workspace fsrl_workspace; /* per-caller decision buffers */

/* Status codes of fsrl_decide (the values of fsrl::DecideStatus). */
enum {
  FSRL_OK = 0,
  FSRL_WRONG_STATE_SIZE = 1,
  FSRL_NON_FINITE_STATE = 2,
  FSRL_BAD_DISCRETE_VALUE = 3,
  FSRL_WORKSPACE_MISMATCH = 4,
  FSRL_PLUGIN_FAILED = 5,
  FSRL_INVALID_ARGUMENT = 100
};

/* Loads a model file and its basis plugin. `plugin` is a plugin file path, a kernel name to find
 * on the plugin path, or NULL for the model's own kernel. On failure returns NULL and writes a
 * NUL-terminated message naming the problem into `error` (if not NULL). */
fsrl_policy* fsrl_policy_load(const char* model_path, const char* plugin, char* error,
                              size_t error_size);
void fsrl_policy_free(fsrl_policy* policy);

size_t fsrl_policy_num_dims(const fsrl_policy* policy);
size_t fsrl_policy_num_agents(const fsrl_policy* policy);
size_t fsrl_policy_num_actions(const fsrl_policy* policy, size_t agent);
size_t fsrl_policy_num_outputs(const fsrl_policy* policy, size_t agent);
/* Value of output `output` of agent `agent`'s action `action`; NaN if out of range. */
double fsrl_policy_action_value(const fsrl_policy* policy, size_t agent, size_t action,
                                size_t output);

fsrl_workspace* fsrl_workspace_create(const fsrl_policy* policy);
void fsrl_workspace_free(fsrl_workspace* workspace);

/* Decides for `state` (num_dims values). Writes each agent's greedy action index into
 * `actions` (num_agents entries). Returns FSRL_OK or a status code. */
int fsrl_decide(const fsrl_policy* policy, fsrl_workspace* workspace, const double* state,
                size_t state_size, int32_t* actions, size_t num_agents);

/* Q-values of agent `agent` from the last successful fsrl_decide; `count` receives their number.
 * The pointer stays valid until the next fsrl_decide with this workspace. */
const float* fsrl_workspace_q_values(const fsrl_workspace* workspace,
                                     const fsrl_policy* policy, size_t agent, size_t* count);

/* A static description of a status code. */
const char* fsrl_status_string(int status);

#ifdef __cplusplus
} /* extern "C" */
#endif

#endif /* FSRL_FSRL_H_ */
