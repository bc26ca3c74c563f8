#include "state_io.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <sstream>

#include "fsrl/text.h"

namespace fsrl::cli {
namespace {

// The deepest nesting of arrays and objects in `text`, outside strings (before parsing, so
// that no parser or printer recurses on hostile input).
int json_depth(const std::string& text) {
  int depth = 0, deepest = 0;
  bool in_string = false, escaped = false;
  for (const char c : text) {
    if (in_string) {
      if (escaped) escaped = false;
      else if (c == '\\') escaped = true;
      else if (c == '"') in_string = false;
    } else if (c == '"') {
      in_string = true;
    } else if (c == '[' || c == '{') {
      deepest = std::max(deepest, ++depth);
    } else if (c == ']' || c == '}') {
      --depth;
    }
  }
  return deepest;
}

}  // namespace

bool is_json_line(const std::string& line, const std::string& format) {
  if (format != "auto") return format == "jsonl";
  const std::size_t first = line.find_first_not_of(" \t");
  return first != std::string::npos && (line[first] == '[' || line[first] == '{');
}

bool read_line(std::istream& in, std::string& line, bool& too_long) {
  line.clear();
  too_long = false;
  std::streambuf* buf = in.rdbuf();
  bool any = false;
  for (;;) {
    const int c = buf->sbumpc();
    if (c == std::char_traits<char>::eof()) {
      in.setstate(std::ios::eofbit);
      return any;
    }
    any = true;
    if (c == '\n') return true;
    if (line.size() < kMaxLineBytes) {
      line.push_back(static_cast<char>(c));
    } else {
      too_long = true;
    }
  }
}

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
    errno = 0;
    const double v = std::strtod(t.c_str(), &end);
    if (end == t.c_str() || *end != '\0') return "'" + escape_text(t, 48) + "' is not a number";
    if (errno == ERANGE && std::isinf(v)) {
      return "'" + escape_text(t, 48) + "' is out of the range of a double";
    }
    out.push_back(v);
  }
  return {};
}

std::string parse_json(const std::string& line, const Model& m, std::vector<double>& out) {
  out.clear();
  if (!is_valid_utf8(line)) return "not JSON: " + text_problem(line);
  if (json_depth(line) > kMaxJsonDepth) {
    return "nested deeper than " + std::to_string(kMaxJsonDepth) + " levels";
  }
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(line);
  } catch (const nlohmann::json::out_of_range&) {
    return "a number is out of the range of a double";
  } catch (const nlohmann::json::exception& e) {
    return std::string("not JSON: ") + escape_text(e.what());
  }
  if (j.is_array()) {
    for (const auto& v : j) {
      if (!v.is_number()) return std::string("array element of type ") + v.type_name() + " is not a number";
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
    if (!known) return "unknown state value '" + escape_text(k, 48) + "'";
  }
  return {};
}

void print_error_line(std::size_t line, const std::string& why, bool json) {
  const std::string shown = shown_text(why);
  if (json) {
    // The replace handler is the last resort that never throws.
    std::printf("{\"error\":%s,\"line\":%zu}\n",
                nlohmann::json(shown).dump(-1, ' ', false, nlohmann::json::error_handler_t::replace).c_str(), line);
  } else {
    std::printf("error: line %zu: %s\n", line, shown.c_str());
  }
  std::fflush(stdout);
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

void print_json(const Policy& p, const Workspace& ws, bool with_q, std::uint64_t version) {
  nlohmann::json j;
  if (version > 0) j["version"] = version;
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


}  // namespace fsrl::cli
