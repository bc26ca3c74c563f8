// fsrl-runtime serve: decide for states on stdin while models and plugins are deployed by
// dropping files into watched folders (docs/hot-swap.md).
//
// A front end of fsrl::Deployer (fsrl/deployer.h): the main thread reads stdin and decides
// through the deployer's PolicySlot; the deployer's watcher thread deploys what is dropped.
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <iostream>
#include <nlohmann/json.hpp>
#include <vector>

#include "commands.h"
#include "fsrl/deployer.h"
#include "fsrl/error.h"
#include "fsrl/signature.h"
#include "fsrl/text.h"
#include "state_io.h"

namespace fsrl::cli {
namespace {

struct ServeArgs {
  std::string model, models_dir, plugins_dir, trusted_keys, format = "auto";
  bool q = false, mismatch = false;
  int timeout_ms = 10000;
  std::size_t max_decision_cost = Policy::Options{}.max_decision_cost;
};

void print_status(const Deployer& deployer) {
  const DeploymentStatus s = deployer.status();
  const nlohmann::json j = {{"model", shown_text(s.model)},   {"plugin", shown_text(s.plugin)},
                            {"accepted", s.accepted},    {"refused", s.refused},
                            {"last_refusal", s.last_refusal}, {"version", s.version},
                            {"kernel", shown_text(s.kernel)}, {"signer_retired", s.signer_retired}};
  std::printf("%s\n", nlohmann::json{{"status", j}}
                          .dump(-1, ' ', false, nlohmann::json::error_handler_t::replace)
                          .c_str());
}

// Decides for stdin lines until EOF. Lines ":status" print the deployment state as JSON.
void serve_stdin(Deployer& deployer, const ServeArgs& args) {
  PolicySlot& slot = deployer.slot();
  auto reader = slot.reader();
  std::vector<double> state;
  std::string line;
  std::size_t line_no = 0;
  bool too_long = false;
  while (read_line(std::cin, line, too_long)) {
    ++line_no;
    if (too_long) {
      print_error_line(line_no, "longer than " + std::to_string(kMaxLineBytes) + " bytes", true);
      continue;
    }
    if (line.find_first_not_of(" \t\r") == std::string::npos || line[0] == '#') continue;
    if (line.rfind(":status", 0) == 0) {
      print_status(deployer);
      std::fflush(stdout);
      continue;
    }
    // Read by the names of the model that decides: one snapshot for both.
    const std::string err = slot.with_current(reader, [&](const Policy& p, Workspace& ws, std::uint64_t version) {
      const bool json = is_json_line(line, args.format);
      std::string why = json ? parse_json(line, p.model(), state) : parse_csv(line, state);
      if (!why.empty()) return why;
      const DecideStatus st = decide(p, state, ws);
      if (st != DecideStatus::kOk) return std::string(to_string(st));
      if (!json) {
        print_csv(p, ws, args.q);
      } else {
        print_json(p, ws, args.q, version);
      }
      return std::string();
    });
    if (!err.empty()) {
      print_error_line(line_no, err, true);  // serve's error answers are JSON whatever the line
    } else {
      std::fflush(stdout);
    }
  }
}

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
  cmd->add_option("--format", a->format,
                  "auto (a line starting with [ or { is JSON, any other CSV; each answered in its own "
                  "format), csv or jsonl")
      ->check(CLI::IsMember({"auto", "csv", "jsonl"}))
      ->capture_default_str();
  cmd->add_flag("--q", a->q, "also print Q-values");
  cmd->add_flag("--allow-kernel-mismatch", a->mismatch,
                "accept models and plugins whose kernels differ");
  cmd->add_option("--check-timeout-ms", a->timeout_ms, "time limit of each out-of-process check")
      ->capture_default_str();
  cmd->add_option("--max-decision-cost", a->max_decision_cost,
                  "refuse models whose decision costs more multiply-adds (active features x actions)")
      ->capture_default_str();
  cmd->add_option("--trusted-keys", a->trusted_keys,
                  "folder of public keys (*.pub, from keygen): refuse every model and plugin "
                  "without a valid signature FILE.sig from one of them")
      ->check(CLI::ExistingDirectory);
  cmd->callback([a, &exit_code] {
    auto log = spdlog::stderr_color_mt("serve");
    log->set_pattern("%Y-%m-%dT%H:%M:%S.%e [%l] %v");
    DeployerOptions options;
    options.models_dir = a->models_dir;
    options.plugins_dir = a->plugins_dir;
    options.deploy.allow_kernel_mismatch = a->mismatch;
    options.deploy.limits.timeout = std::chrono::milliseconds(a->timeout_ms);
    options.deploy.limits.max_decision_cost = a->max_decision_cost;
    options.log = [log](LogLevel level, const std::string& line) {
      log->log(level == LogLevel::kInfo ? spdlog::level::info
               : level == LogLevel::kWarning ? spdlog::level::warn
                                             : spdlog::level::err,
               "{}", line);
    };
    std::unique_ptr<Deployer> deployer;
    try {
      if (!a->trusted_keys.empty()) options.deploy.trusted_keys = TrustedKeys::load_folder(a->trusted_keys);
      deployer = std::make_unique<Deployer>(a->model, std::move(options));
    } catch (const Error& e) {
      log->error("cannot start: {}", shown_text(e.what()));
      exit_code = kExitInvalid;
      return;
    }
    serve_stdin(*deployer, *a);
    deployer.reset();
    log->info("end of input: stopping");
    exit_code = kExitOk;
  });
}

}  // namespace fsrl::cli
