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

#include "fsrl/export.h"

#ifdef __cplusplus
extern "C" {
#endif

/* The version of the runtime library in use, "MAJOR.MINOR.PATCH" (static storage). */
FSRL_API const char* fsrl_version(void);

typedef struct fsrl_policy fsrl_policy;       /* an immutable loaded policy */
typedef struct fsrl_workspace fsrl_workspace; /* per-caller decision buffers */

/* Status codes of fsrl_decide and fsrl_deployer_decide (0-5: the values of fsrl::DecideStatus). */
enum {
  FSRL_OK = 0,
  FSRL_WRONG_STATE_SIZE = 1,
  FSRL_NON_FINITE_STATE = 2,
  FSRL_BAD_DISCRETE_VALUE = 3,
  FSRL_WORKSPACE_MISMATCH = 4,
  FSRL_PLUGIN_FAILED = 5,
  FSRL_INVALID_ARGUMENT = 100,
  FSRL_WRONG_AGENT_COUNT = 101 /* the served model has another number of agents than asked */
};

/* Loads a model file and its basis plugin as untrusted input. `plugin` is a plugin file path, a
 * kernel name to find on the plugin path, or NULL for the model's own kernel. Each file is staged
 * once (a private copy) and checked in the validator child (fsrl-validate, beside the runtime
 * library), where a file that crashes, hangs or exhausts libhdf5, or a plugin that misbehaves in
 * its self-test, is refused; then the same copies are read here (fsrl/untrusted_load.h). A
 * crafted file is an error, never a crash of the caller. On failure returns NULL and writes a
 * NUL-terminated message naming the problem into `error` (if not NULL). */
FSRL_API fsrl_policy* fsrl_policy_load(const char* model_path, const char* plugin, char* error,
                              size_t error_size);
/* As fsrl_policy_load, in this process without the child: for files you made or checked
 * yourself (`fsrl-runtime check`). libhdf5 parses the file here, so a crafted one can crash
 * the caller. */
FSRL_API fsrl_policy* fsrl_policy_load_trusted(const char* model_path, const char* plugin,
                                      char* error, size_t error_size);
/* As fsrl_policy_load_trusted with the model's own installed plugin, but the model and the plugin
 * each need a valid signature FILE.sig beside them from a key in `trusted_keys_dir` (*.pub files
 * from `fsrl-runtime keygen`); each file's private copy is verified before it is parsed or
 * loaded, so libhdf5 sees only bytes a trusted key signed. */
FSRL_API fsrl_policy* fsrl_policy_load_signed(const char* model_path, const char* trusted_keys_dir,
                                     char* error, size_t error_size);
FSRL_API void fsrl_policy_free(fsrl_policy* policy);

FSRL_API size_t fsrl_policy_num_dims(const fsrl_policy* policy);
FSRL_API size_t fsrl_policy_num_agents(const fsrl_policy* policy);
FSRL_API size_t fsrl_policy_num_actions(const fsrl_policy* policy, size_t agent);
FSRL_API size_t fsrl_policy_num_outputs(const fsrl_policy* policy, size_t agent);
/* Value of output `output` of agent `agent`'s action `action`; NaN if out of range. */
FSRL_API double fsrl_policy_action_value(const fsrl_policy* policy, size_t agent, size_t action,
                                size_t output);

FSRL_API fsrl_workspace* fsrl_workspace_create(const fsrl_policy* policy);
FSRL_API void fsrl_workspace_free(fsrl_workspace* workspace);

/* Decides for `state` (num_dims values). Writes each agent's greedy action index into
 * `actions` (num_agents entries). Returns FSRL_OK or a status code. */
FSRL_API int fsrl_decide(const fsrl_policy* policy, fsrl_workspace* workspace, const double* state,
                size_t state_size, int32_t* actions, size_t num_agents);

/* Q-values of agent `agent` from the last successful fsrl_decide; `count` receives their number.
 * The pointer stays valid until the next fsrl_decide with this workspace. NULL and a count of 0
 * for what fsrl_decide refuses: a NULL argument, no such agent, or a workspace made for a policy
 * of another layout (FSRL_WORKSPACE_MISMATCH there). */
FSRL_API const float* fsrl_workspace_q_values(const fsrl_workspace* workspace,
                                     const fsrl_policy* policy, size_t agent, size_t* count);

/* ---- Deploying while serving (fsrl/deployer.h) ----
 * A deployer serves one model and deploys the models (*.h5) and plugins
 * (libfsrl_basis_<kernel>.so) dropped into watched folders, each checked in the validator child
 * and published only if it passes; deciding threads see the new version at their next decision.
 * Thread safety: fsrl_deployer_decide from any number of threads, each with its own reader;
 * the other functions from any thread. Real-time safety: fsrl_deployer_decide allocates nothing,
 * locks nothing and does no I/O; the rest are not real-time safe. */
typedef struct fsrl_deployer fsrl_deployer;
typedef struct fsrl_reader fsrl_reader; /* one per deciding thread */

enum { FSRL_LOG_INFO = 0, FSRL_LOG_WARNING = 1, FSRL_LOG_ERROR = 2 };

typedef struct fsrl_deployer_options {
  size_t struct_size;          /* sizeof(fsrl_deployer_options); set by fsrl_deployer_options_init */
  const char* models_dir;      /* watched for models; NULL: none */
  const char* plugins_dir;     /* watched for plugins; NULL: none (installed plugins) */
  const char* trusted_keys_dir; /* NULL: no signatures needed; else every file needs FILE.sig from
                                 * a key the folder holds at that deploy (read at each one) */
  int allow_kernel_mismatch;   /* accept plugins of another kernel than the model's */
  int check_timeout_ms;        /* time limit of each out-of-process check */
  size_t max_decision_cost;    /* refuse models whose decision costs more multiply-adds */
  size_t max_readers;          /* readers (deciding threads) alive at once */
  /* Called with one line of clean text per event, one call at a time, in order, with no lock of
   * the deployer held: it may call fsrl_deployer_deploy and fsrl_deployer_status. NULL: none. */
  void (*log)(void* user, int level, const char* line);
  void* log_user;
} fsrl_deployer_options;

/* Fills `options` with the defaults (no folders, no keys, 10 s checks, 4 readers). */
FSRL_API void fsrl_deployer_options_init(fsrl_deployer_options* options);

/* Deploys `model_path` as version 1 and starts watching. NULL on failure, with the message in
 * `error`. */
FSRL_API fsrl_deployer* fsrl_deployer_create(const char* model_path, const fsrl_deployer_options* options,
                                    char* error, size_t error_size);
/* Stops watching and frees. Precondition: every reader of it has been freed. */
FSRL_API void fsrl_deployer_free(fsrl_deployer* deployer);

/* Claims a reader slot (NULL with a message if all max_readers are taken). */
FSRL_API fsrl_reader* fsrl_deployer_reader(fsrl_deployer* deployer, char* error, size_t error_size);
FSRL_API void fsrl_reader_free(fsrl_reader* reader);

/* Decides on the version served now. Writes each agent's greedy action into `actions`
 * (num_agents entries, which must equal the served model's agent count: else
 * FSRL_WRONG_AGENT_COUNT) and, if not NULL, the version decided with into `version`. */
FSRL_API int fsrl_deployer_decide(fsrl_deployer* deployer, fsrl_reader* reader, const double* state,
                         size_t state_size, int32_t* actions, size_t num_agents,
                         uint64_t* version);

/* Deploys one file now as a drop would (a model *.h5 or a plugin libfsrl_basis_<kernel>.so):
 * 1 if published, 0 if refused (the reason in `error`), FSRL_INVALID_ARGUMENT for NULLs. */
FSRL_API int fsrl_deployer_deploy(fsrl_deployer* deployer, const char* path, char* error, size_t error_size);

typedef struct fsrl_deployment_status {
  uint64_t version; /* served now; 1 is the initial model */
  long accepted;    /* deploys published after the initial one */
  long refused;
} fsrl_deployment_status;

/* The counts, and the reason of the latest refusal into `last_refusal` ("" if none; may be NULL). */
FSRL_API void fsrl_deployer_status(const fsrl_deployer* deployer, fsrl_deployment_status* status,
                          char* last_refusal, size_t last_refusal_size);

/* A static description of a status code. */
FSRL_API const char* fsrl_status_string(int status);

#ifdef __cplusplus
} /* extern "C" */
#endif

#endif /* FSRL_FSRL_H_ */
