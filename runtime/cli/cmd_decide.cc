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
      "--q), one line per input line: a bad line is answered in place with an error line "
      "(CSV: 'error: line N: why'; JSON: {\"error\": ..., \"line\": N}) and on stderr. Exit code 1 if "
      "any line was invalid.");
  struct Args {
    std::string model, input = "-", format = "auto", plugin;
    bool q = false, mismatch = false;
    Isolation isolation;
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("model", a->model, "model file (.h5)")->required();
  cmd->add_option("-i,--input", a->input, "file of states, - for stdin")->capture_default_str();
  cmd->add_option("--format", a->format,
                  "auto (a line starting with [ or { is JSON, any other CSV; each answered in its own "
                  "format), csv or jsonl")
      ->check(CLI::IsMember({"auto", "csv", "jsonl"}))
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
    // A bad line: answered in place (in the line's format) and on stderr.
    auto refuse = [&](bool json, const std::string& why) {
      print_error_line(line_no, why, json);
      std::fprintf(stderr, "line %zu: %s\n", line_no, why.c_str());
      ++bad;
    };
    while (read_line(in, line, too_long)) {
      ++line_no;
      if (too_long) {
        refuse(a->format == "jsonl", "longer than " + std::to_string(kMaxLineBytes) + " bytes");
        continue;
      }
      if (line.find_first_not_of(" \t\r") == std::string::npos || line[0] == '#') continue;
      const bool json = is_json_line(line, a->format);
      std::string err = json ? parse_json(line, policy->model(), state) : parse_csv(line, state);
      if (err.empty()) {
        const DecideStatus st = decide(*policy, state, ws);
        if (st != DecideStatus::kOk) err = to_string(st);
      }
      if (!err.empty()) {
        refuse(json, err);
        continue;
      }
      if (!json) {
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
