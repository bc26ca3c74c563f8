// The C API: thin wrappers that turn exceptions into messages and status codes.
#include "fsrl/fsrl.h"

#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>

#include "fsrl/error.h"
#include "fsrl/model_file.h"
#include "fsrl/policy.h"

struct fsrl_policy {
  std::shared_ptr<const fsrl::Policy> policy;
};

struct fsrl_workspace {
  fsrl::Workspace workspace;
};

namespace {

void set_error(char* error, std::size_t size, const char* message) {
  if (error != nullptr && size > 0) std::snprintf(error, size, "%s", message);
}

}  // namespace

extern "C" {

fsrl_policy* fsrl_policy_load(const char* model_path, const char* plugin, char* error,
                              size_t error_size) {
  set_error(error, error_size, "");
  if (model_path == nullptr) {
    set_error(error, error_size, "fsrl_policy_load: model_path is NULL");
    return nullptr;
  }
  try {
    fsrl::Model model = fsrl::read_model_file(model_path);
    std::shared_ptr<const fsrl::BasisPlugin> basis;
    const bool is_path = plugin != nullptr && std::strchr(plugin, '/') != nullptr;
    if (is_path) {
      basis = fsrl::BasisPlugin::load(plugin);
    } else {
      basis = fsrl::BasisPlugin::find(plugin != nullptr ? plugin : model.basis.kernel);
    }
    return new fsrl_policy{fsrl::Policy::create(std::move(model), std::move(basis))};
  } catch (const std::exception& e) {
    set_error(error, error_size, e.what());
  } catch (...) {
    set_error(error, error_size, "fsrl_policy_load: unknown error");
  }
  return nullptr;
}

void fsrl_policy_free(fsrl_policy* policy) { delete policy; }

size_t fsrl_policy_num_dims(const fsrl_policy* p) {
  return p ? p->policy->model().state.size() : 0;
}

size_t fsrl_policy_num_agents(const fsrl_policy* p) { return p ? p->policy->num_agents() : 0; }

size_t fsrl_policy_num_actions(const fsrl_policy* p, size_t agent) {
  if (!p || agent >= p->policy->num_agents()) return 0;
  return p->policy->model().agents[agent].num_actions();
}

size_t fsrl_policy_num_outputs(const fsrl_policy* p, size_t agent) {
  if (!p || agent >= p->policy->num_agents()) return 0;
  return p->policy->model().agents[agent].num_outputs();
}

double fsrl_policy_action_value(const fsrl_policy* p, size_t agent, size_t action, size_t output) {
  if (!p || agent >= p->policy->num_agents()) return NAN;
  const fsrl::Agent& a = p->policy->model().agents[agent];
  if (action >= a.num_actions() || output >= a.num_outputs()) return NAN;
  return p->policy->action_value(agent, action, output);
}

fsrl_workspace* fsrl_workspace_create(const fsrl_policy* p) {
  if (!p) return nullptr;
  try {
    return new fsrl_workspace{fsrl::Workspace(*p->policy)};
  } catch (...) {
    return nullptr;
  }
}

void fsrl_workspace_free(fsrl_workspace* w) { delete w; }

int fsrl_decide(const fsrl_policy* p, fsrl_workspace* w, const double* state, size_t state_size,
                int32_t* actions, size_t num_agents) {
  if (!p || !w || !state || !actions || num_agents != p->policy->num_agents()) {
    return FSRL_INVALID_ARGUMENT;
  }
  const fsrl::DecideStatus st = fsrl::decide(*p->policy, {state, state_size}, w->workspace);
  if (st != fsrl::DecideStatus::kOk) return static_cast<int>(st);
  for (size_t k = 0; k < num_agents; ++k) actions[k] = w->workspace.actions()[k];
  return FSRL_OK;
}

const float* fsrl_workspace_q_values(const fsrl_workspace* w, const fsrl_policy* p, size_t agent,
                                     size_t* count) {
  if (!w || !p || agent >= p->policy->num_agents()) {
    if (count) *count = 0;
    return nullptr;
  }
  const auto q = w->workspace.q_values(*p->policy, agent);
  if (count) *count = q.size();
  return q.data();
}

const char* fsrl_status_string(int status) {
  if (status == FSRL_INVALID_ARGUMENT) return "invalid argument (NULL pointer or wrong count)";
  if (status < 0 || status > static_cast<int>(fsrl::DecideStatus::kPluginFailed)) {
    return "unknown status";
  }
  return fsrl::to_string(static_cast<fsrl::DecideStatus>(status));
}

}  // extern "C"
