#pragma once
// Reading states from text lines and printing decisions, shared by `decide` and `serve`.

#include <cstdint>
#include <istream>
#include <string>
#include <vector>

#include "fsrl/policy.h"

namespace fsrl::cli {

// Limits of an input line (docs/runtime.md, "Command line"): longer lines and deeper JSON are
// refused with a message, and the next line is answered.
inline constexpr std::size_t kMaxLineBytes = 64 * 1024;
inline constexpr int kMaxJsonDepth = 2;

// Reads the next line (without its newline) into `line`; false at the end of the input. A line
// longer than kMaxLineBytes is read to its end but not kept: `too_long` says so.
bool read_line(std::istream& in, std::string& line, bool& too_long);

// The input format rule of `decide` and `serve`: "auto" (the default) reads a line that starts
// (after blanks) with '[' or '{' as JSON and any other as CSV, and answers each line in its own
// format; "csv" and "jsonl" read and answer every line so.
bool is_json_line(const std::string& line, const std::string& format);

// Parses "1, 2.5, 3" into values; returns an error text or "". Values beyond the range of a
// double are refused; every error text is clean (input shown escaped, fsrl/text.h).
std::string parse_csv(const std::string& line, std::vector<double>& out);
// Accepts [v0, v1, ...] or {"name": value, ...} (every state dimension by name, nothing else):
// valid UTF-8, nested at most kMaxJsonDepth deep, numbers within the range of a double.
std::string parse_json(const std::string& line, const Model& m, std::vector<double>& out);
// The answer to a bad input line `line`: {"error": why, "line": N} (JSON) or "error: line N:
// why" (CSV), `why` shown as clean text (fsrl/text.h); flushed.
void print_error_line(std::size_t line, const std::string& why, bool json);

// One output line: action values of every agent (then Q-values with `with_q`), as CSV or JSON.
// `version` > 0 adds the policy version to JSON output.
void print_csv(const Policy& p, const Workspace& ws, bool with_q);
void print_json(const Policy& p, const Workspace& ws, bool with_q, std::uint64_t version = 0);

}  // namespace fsrl::cli
