// fsrl-runtime serve: decide for states on stdin while models and plugins are deployed by
// dropping files into watched folders (docs/hot-swap.md).
//
// Threads: the main thread reads stdin and decides through a PolicySlot; a watcher thread waits
// on inotify for files moved or written into the folders, validates them out of process and
// publishes the new snapshot. A refused file is logged and counted; serving goes on.
#include <poll.h>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>
#include <sys/inotify.h>
#include <unistd.h>

#include <atomic>
#include <csignal>
#include <filesystem>
#include <iostream>
#include <mutex>
#include <nlohmann/json.hpp>
#include <thread>
#include <utility>
#include <vector>

#include "commands.h"
#include "fsrl/deploy.h"
#include "fsrl/error.h"
#include "fsrl/policy_slot.h"
#include "fsrl/text.h"
#include "state_io.h"

namespace fsrl::cli {
namespace {

namespace fs = std::filesystem;

struct ServeArgs {
  std::string model, models_dir, plugins_dir, format = "jsonl";
  bool q = false, mismatch = false;
  int timeout_ms = 10000;
  std::size_t max_decision_cost = Policy::Options{}.max_decision_cost;
};

// What is deployed, and what was refused. Guarded by `mutex` (watcher and :status readers).
struct Deployment {
  std::mutex mutex;
  UntrustedModel model;  // the deployed model and its staged copy, for plugins dropped later
  std::string model_path;
  std::string plugin_path;  // empty: the installed plugin of the model's kernel
  long accepted = 0;
  long refused = 0;
  std::string last_refusal;
};

// Text from outside (paths, refusal messages, input) as one escaped line (fsrl/text.h), so that
// a name or a message can neither forge log lines nor break the JSON of :status.
std::string shown(const std::string& s) { return escape_text(s, 1024); }

// A JSON string of clean text; the replace handler is the last resort that never throws.
std::string json_text(const std::string& s) {
  return nlohmann::json(shown(s)).dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

bool is_plugin_file(const std::string& name) {
  return name.rfind("libfsrl_basis_", 0) == 0 && name.size() > 17 &&
         name.compare(name.size() - 3, 3, ".so") == 0;
}

std::string kernel_of_plugin_file(const std::string& name) {
  return name.substr(14, name.size() - 17);
}

class Server {
 public:
  Server(const ServeArgs& args, std::shared_ptr<spdlog::logger> log) : args_(args), log_(std::move(log)) {
    options_.allow_kernel_mismatch = args.mismatch;
    options_.limits.timeout = std::chrono::milliseconds(args.timeout_ms);
    options_.limits.max_decision_cost = args.max_decision_cost;
  }

  // Loads the initial model (with a dropped plugin of its kernel, if the plugins folder has one).
  void start() {
    UntrustedModel model = stage_model(args_.model, options_);
    const std::string plugin = plugin_for(model.model.basis.kernel);
    slot_ = std::make_unique<PolicySlot>(bind_untrusted(model, plugin, options_), 4);
    deployment_.model = std::move(model);
    deployment_.model_path = args_.model;
    deployment_.plugin_path = plugin;
    log_->info("serving {} (kernel '{}', version 1)", shown(args_.model),
               slot_->current()->features().plugin().name());
  }

  // The watcher thread's body: returns when `stop_fd` becomes readable.
  void watch(int stop_fd) {
    const int fd = inotify_init1(IN_CLOEXEC | IN_NONBLOCK);
    if (fd < 0) {
      log_->error("inotify unavailable: not watching folders");
      return;
    }
    const std::uint32_t mask = IN_MOVED_TO | IN_CLOSE_WRITE;
    const int models_wd = args_.models_dir.empty() ? -1
                          : inotify_add_watch(fd, args_.models_dir.c_str(), mask);
    const int plugins_wd = args_.plugins_dir.empty() ? -1
                           : inotify_add_watch(fd, args_.plugins_dir.c_str(), mask);
    if (!args_.models_dir.empty() && models_wd < 0) log_->error("cannot watch {}", shown(args_.models_dir));
    if (!args_.plugins_dir.empty() && plugins_wd < 0) log_->error("cannot watch {}", shown(args_.plugins_dir));
    alignas(inotify_event) char buf[16 * 1024];
    auto stopping = [&] {
      pollfd p{stop_fd, POLLIN, 0};
      return ::poll(&p, 1, 0) > 0;
    };
    for (;;) {
      pollfd fds[2] = {{fd, POLLIN, 0}, {stop_fd, POLLIN, 0}};
      if (::poll(fds, 2, -1) < 0) continue;
      if (fds[1].revents != 0) break;
      // Everything queued, coalesced: a name that changed many times while a check ran is
      // handled once, for what it holds now (it is staged then), in the order of its last event.
      std::vector<std::pair<int, std::string>> pending;
      for (;;) {
        const ssize_t n = ::read(fd, buf, sizeof buf);
        if (n <= 0) break;  // EAGAIN: drained
        for (ssize_t off = 0; off < n;) {
          const auto* ev = reinterpret_cast<const inotify_event*>(buf + off);
          off += static_cast<ssize_t>(sizeof(inotify_event) + ev->len);
          if (ev->mask & IN_Q_OVERFLOW) log_->warn("the folders changed faster than inotify could queue; some drops may be missed");
          if (ev->len == 0) continue;
          const std::string name = ev->name;
          if (name.empty() || name[0] == '.') continue;  // temporaries of atomic writes
          std::erase(pending, std::pair<int, std::string>(ev->wd, name));
          pending.emplace_back(ev->wd, name);
        }
      }
      for (const auto& [wd, name] : pending) {
        if (stopping()) break;
        // The last resort: nothing a file does may end the watcher, and with it the deploys.
        try {
          if (wd == models_wd && fs::path(name).extension() == ".h5") {
            deploy_model((fs::path(args_.models_dir) / name).string());
          } else if (wd == plugins_wd && is_plugin_file(name)) {
            deploy_plugin((fs::path(args_.plugins_dir) / name).string(), kernel_of_plugin_file(name));
          }
        } catch (const std::exception& e) {
          log_->error("while handling {}: {} (still serving version {})", shown(name), shown(e.what()),
                      slot_->version());
        } catch (...) {
          log_->error("while handling {}: an unknown error (still serving version {})", shown(name),
                      slot_->version());
        }
      }
    }
    ::close(fd);
  }

  // Decides for stdin lines until EOF. Lines ":status" print the deployment state as JSON.
  void serve_stdin() {
    auto reader = slot_->reader();
    std::vector<double> state;
    std::string line;
    std::size_t line_no = 0;
    bool too_long = false;
    while (read_line(std::cin, line, too_long)) {
      ++line_no;
      if (too_long) {
        std::printf("{\"error\":\"longer than %zu bytes\",\"line\":%zu}\n", kMaxLineBytes, line_no);
        std::fflush(stdout);
        continue;
      }
      if (line.find_first_not_of(" \t\r") == std::string::npos || line[0] == '#') continue;
      if (line.rfind(":status", 0) == 0) {
        print_status();
        continue;
      }
      const auto current = slot_->current();  // for parsing by name; decisions use the slot
      std::string err = args_.format == "csv" ? parse_csv(line, state)
                                              : parse_json(line, current->model(), state);
      if (err.empty()) {
        const DecideStatus st = slot_->decide(
            reader, state, [&](const Policy& p, const Workspace& ws, std::uint64_t version) {
              if (args_.format == "csv") {
                print_csv(p, ws, args_.q);
              } else {
                print_json(p, ws, args_.q, version);
              }
            });
        if (st != DecideStatus::kOk) err = to_string(st);
      }
      if (!err.empty()) {
        std::printf("{\"error\":%s,\"line\":%zu}\n", json_text(err).c_str(), line_no);
      }
      std::fflush(stdout);
    }
  }

 private:
  // The dropped plugin for `kernel`, if the plugins folder has one; else "" (installed).
  std::string plugin_for(const std::string& kernel) const {
    if (args_.plugins_dir.empty()) return {};
    const fs::path p = fs::path(args_.plugins_dir) / BasisPlugin::file_name(kernel);
    std::error_code ec;
    return fs::exists(p, ec) ? p.string() : std::string();
  }

  // A model is staged once: checked and loaded from the same private copy.
  void deploy_model(const std::string& path) {
    try {
      UntrustedModel model = stage_model(path, options_);
      const std::string plugin = plugin_for(model.model.basis.kernel);
      auto policy = bind_untrusted(model, plugin, options_);
      publish(std::move(policy), std::move(model), path, plugin, "model " + path);
    } catch (const Error& e) {
      refuse("model " + path, e.what());
    }
  }

  // A plugin is bound to the model the server holds (its staged copy), never to what its path
  // holds now.
  void deploy_plugin(const std::string& path, const std::string& kernel) {
    UntrustedModel model;
    std::string model_path;
    {
      std::lock_guard<std::mutex> lock(deployment_.mutex);
      model = deployment_.model;
      model_path = deployment_.model_path;
    }
    const std::string kernel_now = model.model.basis.kernel;
    if (kernel != kernel_now && !args_.mismatch) {
      refuse("plugin " + path, "kernel '" + kernel + "' is not the deployed model's kernel '" +
                                   kernel_now + "' (start with --allow-kernel-mismatch to swap it)");
      return;
    }
    try {
      auto policy = bind_untrusted(model, path, options_);
      publish(std::move(policy), std::move(model), model_path, path, "plugin " + path);
    } catch (const Error& e) {
      refuse("plugin " + path, e.what());
    }
  }

  void publish(std::shared_ptr<const Policy> policy, UntrustedModel staged, const std::string& model,
               const std::string& plugin, const std::string& what) {
    const std::string kernel = policy->features().plugin().name();
    const std::uint64_t version = slot_->publish(std::move(policy));
    std::lock_guard<std::mutex> lock(deployment_.mutex);
    deployment_.model = std::move(staged);
    deployment_.model_path = model;
    deployment_.plugin_path = plugin;
    ++deployment_.accepted;
    log_->info("deployed {} (kernel '{}', version {})", shown(what), shown(kernel), version);
  }

  void refuse(const std::string& what, const std::string& why) {
    std::lock_guard<std::mutex> lock(deployment_.mutex);
    ++deployment_.refused;
    deployment_.last_refusal = shown(why);
    log_->warn("refused {}: {} (refused so far: {}; still serving version {})", shown(what), shown(why),
               deployment_.refused, slot_->version());
  }

  void print_status() {
    nlohmann::json j;
    {
      std::lock_guard<std::mutex> lock(deployment_.mutex);
      j["model"] = shown(deployment_.model_path);
      j["plugin"] = shown(deployment_.plugin_path);
      j["accepted"] = deployment_.accepted;
      j["refused"] = deployment_.refused;
      j["last_refusal"] = deployment_.last_refusal;
    }
    j["version"] = slot_->version();
    j["kernel"] = slot_->current()->features().plugin().name();
    std::printf("%s\n", nlohmann::json{{"status", j}}
                           .dump(-1, ' ', false, nlohmann::json::error_handler_t::replace)
                           .c_str());
    std::fflush(stdout);
  }

  ServeArgs args_;
  std::shared_ptr<spdlog::logger> log_;
  DeployOptions options_;
  std::unique_ptr<PolicySlot> slot_;
  Deployment deployment_;
};

}  // namespace

void add_serve(CLI::App& app, int& exit_code) {
  auto* cmd = app.add_subcommand(
      "serve",
      "Decide for states on stdin (one per line, like `decide`) while watching folders: a model "
      "(*.h5) or plugin (libfsrl_basis_<kernel>.so) moved into them is validated out of process "
      "and swapped in without a restart; a bad one is refused with a log line on stderr. A line "
      "':status' prints the deployment state. Exits at the end of stdin.");
  auto a = std::make_shared<ServeArgs>();
  cmd->add_option("--model", a->model, "model to serve first")->required();
  cmd->add_option("--watch-models", a->models_dir, "folder to watch for model files")
      ->check(CLI::ExistingDirectory);
  cmd->add_option("--watch-plugins", a->plugins_dir, "folder to watch for basis plugins")
      ->check(CLI::ExistingDirectory);
  cmd->add_option("--format", a->format, "csv or jsonl, for input and output")
      ->check(CLI::IsMember({"csv", "jsonl"}))
      ->capture_default_str();
  cmd->add_flag("--q", a->q, "also print Q-values");
  cmd->add_flag("--allow-kernel-mismatch", a->mismatch,
                "accept models and plugins whose kernels differ");
  cmd->add_option("--check-timeout-ms", a->timeout_ms, "time limit of each out-of-process check")
      ->capture_default_str();
  cmd->add_option("--max-decision-cost", a->max_decision_cost,
                  "refuse models whose decision costs more multiply-adds (active features x actions)")
      ->capture_default_str();
  cmd->callback([a, &exit_code] {
    auto log = spdlog::stderr_color_mt("serve");
    log->set_pattern("%Y-%m-%dT%H:%M:%S.%e [%l] %v");
    Server server(*a, log);
    try {
      server.start();
    } catch (const Error& e) {
      log->error("cannot start: {}", shown(e.what()));
      exit_code = kExitInvalid;
      return;
    }
    int stop[2];
    if (::pipe(stop) != 0) {
      log->error("cannot create a pipe");
      exit_code = kExitInvalid;
      return;
    }
    std::thread watcher([&] { server.watch(stop[0]); });
    server.serve_stdin();
    const char byte = 1;
    if (::write(stop[1], &byte, 1) != 1) log->error("cannot stop the watcher");
    watcher.join();
    ::close(stop[0]);
    ::close(stop[1]);
    log->info("end of input: stopping");
    exit_code = kExitOk;
  });
}

}  // namespace fsrl::cli
