#pragma once
// Reading states from text lines and printing decisions, shared by `decide` and `serve`.

#include <cstdint>
#include <string>
#include <vector>

#include "fsrl/policy.h"

namespace fsrl::cli {

// Parses "1, 2.5, 3" into values; returns an error text or "".
std::string parse_csv(const std::string& line, std::vector<double>& out);
// Accepts [v0, v1, ...] or {"name": value, ...} (every state dimension by name, nothing else).
std::string parse_json(const std::string& line, const Model& m, std::vector<double>& out);
// One output line: action values of every agent (then Q-values with `with_q`), as CSV or JSON.
// `version` > 0 adds the policy version to JSON output.
void print_csv(const Policy& p, const Workspace& ws, bool with_q);
void print_json(const Policy& p, const Workspace& ws, bool with_q, std::uint64_t version = 0);

}  // namespace fsrl::cli
