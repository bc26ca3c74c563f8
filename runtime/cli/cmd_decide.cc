// fsrl-runtime decide: one decision per input line (CSV or JSON lines), printed as action
// values and optionally Q-values. A bad line is reported with its number and skipped.
#include <cstdio>
#include <fstream>
#include <iostream>

#include "commands.h"
#include "fsrl/error.h"
#include "state_io.h"

namespace fsrl::cli {

void add_decide(CLI::App& app, int& exit_code) {
  auto* cmd = app.add_subcommand(
      "decide",
      "Decide for states read one per line (CSV: values in state order; JSON lines: an array, or "
      "an object keyed by state names). Prints each agent's action values (and Q-values with "
      "--q). Exit code 1 if any line was invalid.");
  struct Args {
    std::string model, input = "-", format = "csv", plugin;
    bool q = false, mismatch = false;
    Isolation isolation;
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("model", a->model, "model file (.h5)")->required();
  cmd->add_option("-i,--input", a->input, "file of states, - for stdin")->capture_default_str();
  cmd->add_option("--format", a->format, "csv or jsonl (output uses the same format)")
      ->check(CLI::IsMember({"csv", "jsonl"}))
      ->capture_default_str();
  cmd->add_flag("--q", a->q, "also print Q-values (all agents, agent after agent)");
  cmd->add_option("--plugin", a->plugin, "plugin file or kernel name (default: the model's)");
  cmd->add_flag("--allow-kernel-mismatch", a->mismatch,
                "accept a plugin whose kernel differs from the model's");
  add_isolation_options(cmd, a->isolation);
  cmd->callback([a, &exit_code] {
    std::shared_ptr<const Policy> policy;
    try {
      policy = load_policy(a->model, a->plugin, a->mismatch, a->isolation);
    } catch (const Error& e) {
      print_error("invalid", e.what());
      exit_code = kExitInvalid;
      return;
    }
    std::ifstream file;
    if (a->input != "-") {
      file.open(a->input);
      if (!file) {
        print_error("error", "cannot open input '" + a->input + "'");
        exit_code = kExitInvalid;
        return;
      }
    }
    std::istream& in = a->input == "-" ? std::cin : file;
    Workspace ws(*policy);
    std::vector<double> state;
    std::string line;
    std::size_t line_no = 0, bad = 0;
    bool too_long = false;
    while (read_line(in, line, too_long)) {
      ++line_no;
      if (too_long) {
        std::fprintf(stderr, "line %zu: longer than %zu bytes\n", line_no, kMaxLineBytes);
        ++bad;
        continue;
      }
      if (line.find_first_not_of(" \t\r") == std::string::npos || line[0] == '#') continue;
      std::string err = a->format == "csv" ? parse_csv(line, state)
                                           : parse_json(line, policy->model(), state);
      if (err.empty()) {
        const DecideStatus st = decide(*policy, state, ws);
        if (st != DecideStatus::kOk) err = to_string(st);
      }
      if (!err.empty()) {
        std::fprintf(stderr, "line %zu: %s\n", line_no, err.c_str());
        ++bad;
        continue;
      }
      if (a->format == "csv") {
        print_csv(*policy, ws, a->q);
      } else {
        print_json(*policy, ws, a->q);
      }
      std::fflush(stdout);
    }
    exit_code = bad == 0 ? kExitOk : kExitInvalid;
  });
}

}  // namespace fsrl::cli
