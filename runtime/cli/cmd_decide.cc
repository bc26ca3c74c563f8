// fsrl-runtime decide: one decision per input line (CSV or JSON lines), printed as action
// values and optionally Q-values. A bad line is reported with its number and skipped.
#include <cstdio>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "commands.h"
#include "fsrl/error.h"

namespace fsrl::cli {
namespace {

// Parses "1, 2.5, 3" into values; returns an error text or "".
std::string parse_csv(const std::string& line, std::vector<double>& out) {
  out.clear();
  std::stringstream ss(line);
  std::string cell;
  while (std::getline(ss, cell, ',')) {
    const auto b = cell.find_first_not_of(" \t\r");
    const auto e = cell.find_last_not_of(" \t\r");
    if (b == std::string::npos) return "empty value " + std::to_string(out.size() + 1);
    const std::string t = cell.substr(b, e - b + 1);
    char* end = nullptr;
    const double v = std::strtod(t.c_str(), &end);
    if (end == t.c_str() || *end != '\0') return "'" + t + "' is not a number";
    out.push_back(v);
  }
  return {};
}

// Accepts [v0, v1, ...] or {"name": value, ...} (every state dimension by name, nothing else).
std::string parse_json(const std::string& line, const Model& m, std::vector<double>& out) {
  out.clear();
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(line);
  } catch (const nlohmann::json::parse_error& e) {
    return std::string("not JSON: ") + e.what();
  }
  if (j.is_array()) {
    for (const auto& v : j) {
      if (!v.is_number()) return "array element " + v.dump() + " is not a number";
      out.push_back(v.get<double>());
    }
    return {};
  }
  if (!j.is_object()) return "expected an array or an object of state values";
  for (const StateDim& d : m.state) {
    if (!j.contains(d.name)) return "missing state value '" + d.name + "'";
    if (!j[d.name].is_number()) return "state value '" + d.name + "' is not a number";
    out.push_back(j[d.name].get<double>());
  }
  for (const auto& [k, v] : j.items()) {
    bool known = false;
    for (const StateDim& d : m.state) known = known || d.name == k;
    if (!known) return "unknown state value '" + k + "'";
  }
  return {};
}

void print_csv(const Policy& p, const Workspace& ws, bool with_q) {
  std::string line;
  char buf[64];
  for (std::size_t k = 0; k < p.num_agents(); ++k) {
    for (std::size_t o = 0; o < p.model().agents[k].num_outputs(); ++o) {
      std::snprintf(buf, sizeof buf, "%s%.9g", line.empty() ? "" : ",",
                    p.action_value(k, static_cast<std::size_t>(ws.actions()[k]), o));
      line += buf;
    }
  }
  if (with_q) {
    for (float q : ws.q_values()) {
      std::snprintf(buf, sizeof buf, ",%.9g", static_cast<double>(q));
      line += buf;
    }
  }
  std::printf("%s\n", line.c_str());
}

void print_json(const Policy& p, const Workspace& ws, bool with_q) {
  nlohmann::json j;
  for (std::size_t k = 0; k < p.num_agents(); ++k) {
    const Agent& a = p.model().agents[k];
    const auto action = static_cast<std::size_t>(ws.actions()[k]);
    j["action_index"][a.name] = action;
    for (std::size_t o = 0; o < a.num_outputs(); ++o) {
      j["actions"][a.outputs[o]] = p.action_value(k, action, o);
    }
    if (with_q) {
      const auto q = ws.q_values(p, k);
      j["q"][a.name] = std::vector<float>(q.begin(), q.end());
    }
  }
  std::printf("%s\n", j.dump().c_str());
}

}  // namespace

void add_decide(CLI::App& app, int& exit_code) {
  auto* cmd = app.add_subcommand(
      "decide",
      "Decide for states read one per line (CSV: values in state order; JSON lines: an array, or "
      "an object keyed by state names). Prints each agent's action values (and Q-values with "
      "--q). Exit code 1 if any line was invalid.");
  struct Args {
    std::string model, input = "-", format = "csv", plugin;
    bool q = false, mismatch = false;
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
  cmd->callback([a, &exit_code] {
    std::shared_ptr<const Policy> policy;
    try {
      policy = load_policy(a->model, a->plugin, a->mismatch);
    } catch (const Error& e) {
      std::fprintf(stderr, "invalid: %s\n", e.what());
      exit_code = kExitInvalid;
      return;
    }
    std::ifstream file;
    if (a->input != "-") {
      file.open(a->input);
      if (!file) {
        std::fprintf(stderr, "error: cannot open input '%s'\n", a->input.c_str());
        exit_code = kExitInvalid;
        return;
      }
    }
    std::istream& in = a->input == "-" ? std::cin : file;
    Workspace ws(*policy);
    std::vector<double> state;
    std::string line;
    std::size_t line_no = 0, bad = 0;
    while (std::getline(in, line)) {
      ++line_no;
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
