// The C API: thin wrappers that turn exceptions into messages and status codes.
#include "fsrl/fsrl.h"

#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>

#include "fsrl/deployer.h"
#include "fsrl/error.h"
#include "fsrl/model_file.h"
#include "fsrl/policy.h"
#include "fsrl/signature.h"
#include "fsrl/untrusted_load.h"
#include "fsrl/version.h"

struct fsrl_policy {
  std::shared_ptr<const fsrl::Policy> policy;
};

struct fsrl_workspace {
  fsrl::Workspace workspace;
};

struct fsrl_deployer {
  std::unique_ptr<fsrl::Deployer> deployer;
};

struct fsrl_reader {
  fsrl::PolicySlot::Reader reader;
  fsrl_deployer* owner;
};

namespace {

void set_error(char* error, std::size_t size, const char* message) {
  if (error != nullptr && size > 0) std::snprintf(error, size, "%s", message);
}

// Runs `body` and returns what it returns; an exception becomes the message in `error` and
// `failed` is returned, so that none crosses the C boundary.
template <typename Result, typename Body>
Result guarded(char* error, std::size_t size, const char* function, Result failed, Body&& body) {
  try {
    return body();
  } catch (const std::exception& e) {
    set_error(error, size, e.what());
  } catch (...) {
    set_error(error, size, (std::string(function) + ": unknown error").c_str());
  }
  return failed;
}

bool is_plugin_path(const char* plugin) { return plugin != nullptr && std::strchr(plugin, '/') != nullptr; }

// A load entry point: the error cleared, a NULL model path refused, `load` guarded.
template <typename Load>
fsrl_policy* load_entry(const char* function, const char* model_path, char* error, size_t error_size, Load&& load) {
  set_error(error, error_size, "");
  if (model_path == nullptr) {
    set_error(error, error_size, (std::string(function) + ": model_path is NULL").c_str());
    return nullptr;
  }
  return guarded(error, error_size, function, static_cast<fsrl_policy*>(nullptr), load);
}

}  // namespace

namespace fsrl {

const char* version() { return FSRL_VERSION; }

}  // namespace fsrl

extern "C" {

const char* fsrl_version(void) { return FSRL_VERSION; }

fsrl_policy* fsrl_policy_load(const char* model_path, const char* plugin, char* error,
                              size_t error_size) {
  return load_entry("fsrl_policy_load", model_path, error, error_size, [&] {
    std::string plugin_path;  // empty: the model's own kernel, installed
    if (is_plugin_path(plugin)) {
      plugin_path = plugin;
    } else if (plugin != nullptr) {
      plugin_path = fsrl::BasisPlugin::locate(plugin);
    }
    return new fsrl_policy{fsrl::load_untrusted(model_path, plugin_path)};
  });
}

fsrl_policy* fsrl_policy_load_trusted(const char* model_path, const char* plugin, char* error,
                                      size_t error_size) {
  return load_entry("fsrl_policy_load_trusted", model_path, error, error_size, [&] {
    fsrl::Model model = fsrl::read_model_file(model_path);
    std::shared_ptr<const fsrl::BasisPlugin> basis;
    if (is_plugin_path(plugin)) {
      basis = fsrl::BasisPlugin::load(plugin);
    } else {
      basis = fsrl::BasisPlugin::find(plugin != nullptr ? plugin : model.basis.kernel);
    }
    return new fsrl_policy{fsrl::Policy::create(std::move(model), std::move(basis))};
  });
}

fsrl_policy* fsrl_policy_load_signed(const char* model_path, const char* trusted_keys_dir,
                                     char* error, size_t error_size) {
  set_error(error, error_size, "");
  if (model_path == nullptr || trusted_keys_dir == nullptr) {
    set_error(error, error_size, "fsrl_policy_load_signed: model_path or trusted_keys_dir is NULL");
    return nullptr;
  }
  return guarded(error, error_size, "fsrl_policy_load_signed", static_cast<fsrl_policy*>(nullptr), [&] {
    const auto keys = fsrl::TrustedKeys::load_folder(trusted_keys_dir);
    return new fsrl_policy{fsrl::Policy::load(model_path, *keys)};
  });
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
  // The checks of fsrl_decide: a workspace made for another layout has no Q-values of `p`.
  const auto q = w && p ? w->workspace.q_values(*p->policy, agent) : std::span<const float>{};
  if (count) *count = q.size();
  return q.empty() ? nullptr : q.data();
}

void fsrl_deployer_options_init(fsrl_deployer_options* o) {
  if (o == nullptr) return;
  const fsrl::DeployerOptions defaults;
  *o = fsrl_deployer_options{};
  o->struct_size = sizeof(fsrl_deployer_options);
  o->check_timeout_ms = static_cast<int>(defaults.deploy.limits.timeout.count());
  o->max_decision_cost = defaults.deploy.limits.max_decision_cost;
  o->max_readers = defaults.max_readers;
}

fsrl_deployer* fsrl_deployer_create(const char* model_path, const fsrl_deployer_options* o,
                                    char* error, size_t error_size) {
  set_error(error, error_size, "");
  if (model_path == nullptr || o == nullptr) {
    set_error(error, error_size, "fsrl_deployer_create: model_path or options is NULL");
    return nullptr;
  }
  if (o->struct_size != sizeof(fsrl_deployer_options)) {
    set_error(error, error_size,
              "fsrl_deployer_create: options.struct_size is not sizeof(fsrl_deployer_options) "
              "(call fsrl_deployer_options_init, and build against this runtime's fsrl.h)");
    return nullptr;
  }
  if (o->check_timeout_ms <= 0 || o->max_readers == 0) {
    set_error(error, error_size, "fsrl_deployer_create: check_timeout_ms and max_readers must be positive");
    return nullptr;
  }
  return guarded(error, error_size, "fsrl_deployer_create", static_cast<fsrl_deployer*>(nullptr), [&] {
    fsrl::DeployerOptions options;
    options.models_dir = o->models_dir ? o->models_dir : "";
    options.plugins_dir = o->plugins_dir ? o->plugins_dir : "";
    options.deploy.allow_kernel_mismatch = o->allow_kernel_mismatch != 0;
    options.deploy.limits.timeout = std::chrono::milliseconds(o->check_timeout_ms);
    options.deploy.limits.max_decision_cost = o->max_decision_cost;
    options.max_readers = o->max_readers;
    if (o->trusted_keys_dir) options.deploy.trusted_keys = fsrl::TrustedKeys::load_folder(o->trusted_keys_dir);
    if (o->log) {
      options.log = [log = o->log, user = o->log_user](fsrl::LogLevel level, const std::string& line) {
        log(user, static_cast<int>(level), line.c_str());
      };
    }
    return new fsrl_deployer{std::make_unique<fsrl::Deployer>(model_path, std::move(options))};
  });
}

void fsrl_deployer_free(fsrl_deployer* deployer) { delete deployer; }

fsrl_reader* fsrl_deployer_reader(fsrl_deployer* d, char* error, size_t error_size) {
  set_error(error, error_size, "");
  if (d == nullptr) {
    set_error(error, error_size, "fsrl_deployer_reader: deployer is NULL");
    return nullptr;
  }
  return guarded(error, error_size, "fsrl_deployer_reader", static_cast<fsrl_reader*>(nullptr), [&] {
    return new fsrl_reader{d->deployer->slot().reader(), d};
  });
}

void fsrl_reader_free(fsrl_reader* reader) { delete reader; }

int fsrl_deployer_decide(fsrl_deployer* d, fsrl_reader* r, const double* state, size_t state_size,
                         int32_t* actions, size_t num_agents, uint64_t* version) {
  if (!d || !r || r->owner != d || !state || !actions) return FSRL_INVALID_ARGUMENT;
  int result = FSRL_OK;
  const fsrl::DecideStatus st = d->deployer->slot().decide(
      r->reader, {state, state_size},
      [&](const fsrl::Policy& p, const fsrl::Workspace& ws, std::uint64_t v) {
        if (p.num_agents() != num_agents) {
          result = FSRL_WRONG_AGENT_COUNT;
          return;
        }
        for (size_t k = 0; k < num_agents; ++k) actions[k] = ws.actions()[k];
        if (version) *version = v;
      });
  return st != fsrl::DecideStatus::kOk ? static_cast<int>(st) : result;
}

int fsrl_deployer_deploy(fsrl_deployer* d, const char* path, char* error, size_t error_size) {
  set_error(error, error_size, "");
  if (d == nullptr || path == nullptr) {
    set_error(error, error_size, "fsrl_deployer_deploy: deployer or path is NULL");
    return FSRL_INVALID_ARGUMENT;
  }
  return guarded(error, error_size, "fsrl_deployer_deploy", 0, [&] {
    const std::string p = path;
    const bool plugin = fsrl::is_plugin_file_name(std::filesystem::path(p).filename().string());
    std::string why;
    const bool ok = plugin ? d->deployer->deploy_plugin(p, &why) : d->deployer->deploy_model(p, &why);
    if (!ok) set_error(error, error_size, why.c_str());
    return ok ? 1 : 0;
  });
}

void fsrl_deployer_status(const fsrl_deployer* d, fsrl_deployment_status* status, char* last_refusal,
                          size_t last_refusal_size) {
  set_error(last_refusal, last_refusal_size, "");
  if (d == nullptr) return;
  try {
    const fsrl::DeploymentStatus s = d->deployer->status();
    if (status) *status = fsrl_deployment_status{s.version, s.accepted, s.refused};
    set_error(last_refusal, last_refusal_size, s.last_refusal.c_str());
  } catch (...) {
    set_error(last_refusal, last_refusal_size, "fsrl_deployer_status: out of memory");
  }
}

const char* fsrl_status_string(int status) {
  if (status == FSRL_INVALID_ARGUMENT) return "invalid argument (NULL pointer or wrong count)";
  if (status == FSRL_WRONG_AGENT_COUNT) return "the served model has another number of agents";
  if (status < 0 || status > static_cast<int>(fsrl::DecideStatus::kPluginFailed)) {
    return "unknown status";
  }
  return fsrl::to_string(static_cast<fsrl::DecideStatus>(status));
}

}  // extern "C"
