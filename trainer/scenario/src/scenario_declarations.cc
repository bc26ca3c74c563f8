#include "scenario_declarations.h"

#include <lua.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <sstream>

#include "fsrl/error.h"
#include "fsrl/text.h"
#include "fsrl/scenario/lua_table.h"

namespace fsrl::trainer {
namespace {

std::string list(const std::vector<std::string>& names) {
  std::string s;
  for (const auto& n : names) s += (s.empty() ? "" : ", ") + n;
  return s;
}

Scenario::Declarations& decl_of(lua_State* L);

// The command line's overrides of `section` over the declaration's table (stack index 1): a copy
// of the table with them set, so that the script's own table stays as it wrote it.
void apply_overrides(lua_State* L, const std::string& section) {
  auto& d = decl_of(L);
  const auto it = d.overrides.find(section);
  if (it == d.overrides.end()) return;
  lua_newtable(L);
  lua_pushnil(L);
  while (lua_next(L, 1) != 0) {
    lua_pushvalue(L, -2);
    lua_insert(L, -2);
    lua_rawset(L, -4);
  }
  for (const auto& [key, text] : it->second) {
    lua_pushlstring(L, key.data(), key.size());
    char* end = nullptr;
    const double v = std::strtod(text.c_str(), &end);
    if (text == "true" || text == "false") {
      lua_pushboolean(L, text == "true");
    } else if (!text.empty() && end == text.c_str() + text.size() && std::isfinite(v)) {
      lua_pushnumber(L, v);
    } else {
      lua_pushlstring(L, text.data(), text.size());
    }
    lua_rawset(L, -3);
  }
  lua_replace(L, 1);
  d.overridden.insert(section);
}

// The table argument of a declaration function, read strictly (raw accesses only).
class DeclTable {
 public:
  DeclTable(lua_State* L, const std::string& what, std::vector<std::string> known,
            bool list_allowed = false)
      : L_(L), what_(what), known_(std::move(known)) {
    if (!lua_istable(L, 1) || lua_gettop(L) != 1) {
      throw ScriptError(what + " takes one table: " + what + " { ... }");
    }
    apply_overrides(L, what);
    lua_pushnil(L);
    while (lua_next(L, 1) != 0) {
      lua_pop(L, 1);
      if (lua_type(L, -1) == LUA_TSTRING) {
        std::size_t len = 0;
        const char* text = lua_tolstring(L, -1, &len);
        const std::string_view key(text, len);
        bool ok = false;
        for (const auto& k : known_) ok = ok || k == key;
        if (!ok) {
          const std::string shown = fsrl::escape_text(key, 48);
          lua_pop(L, 1);
          throw ScriptError(what + ": unknown key '" + shown + "' (expected: " +
                                   list(known_) + ")");
        }
      } else if (!(list_allowed && lua_isinteger(L, -1))) {
        lua_pop(L, 1);
        throw ScriptError(what + ": unexpected non-name key");
      }
    }
  }
  bool has(const char* key) const {
    const bool present = lua_getfield_raw(key) != LUA_TNIL;
    lua_pop(L_, 1);
    return present;
  }
  double number(const char* key) const {
    push_field(key, LUA_TNUMBER, "a number");
    const double v = lua_tonumber(L_, -1);
    lua_pop(L_, 1);
    if (!std::isfinite(v)) throw ScriptError(what_ + ": '" + key + "' must be finite");
    return v;
  }
  double number(const char* key, double fallback) const {
    return has(key) ? number(key) : fallback;
  }
  std::int64_t integer(const char* key, std::int64_t lo) const {
    const double v = number(key);
    if (v != std::floor(v) || v < static_cast<double>(lo) || v > 1e9) {
      throw ScriptError(what_ + ": '" + key + "' must be an integer >= " +
                               std::to_string(lo));
    }
    return static_cast<std::int64_t>(v);
  }
  /// A string of at most kMaxStringLength bytes of clean text (fsrl/text.h): it ends up in the
  /// model file, where every reader must see the same name.
  std::string string(const char* key) const {
    push_field(key, LUA_TSTRING, "a string");
    std::size_t len = 0;
    const char* text = lua_tolstring(L_, -1, &len);
    if (len > kMaxStringLength) {
      lua_pop(L_, 1);
      throw ScriptError(what_ + ": '" + key + "' is " + std::to_string(len) +
                               " bytes long, more than the limit of " +
                               std::to_string(kMaxStringLength));
    }
    std::string s(text, len);
    lua_pop(L_, 1);
    if (const std::string problem = fsrl::text_problem(s); !problem.empty()) {
      throw ScriptError(what_ + ": '" + key + "' is not clean text: " + problem + " ('" +
                               fsrl::escape_text(s, 48) + "')");
    }
    return s;
  }
  /// A name that goes into the model file as a state dimension or agent: the format's rule.
  std::string name() const {
    std::string s = string("name");
    if (!is_model_name(s)) {
      throw ScriptError(what_ + ": name '" + fsrl::escape_text(s, 48) +
                               "' is not a name of the model format (1 to 256 of [A-Za-z0-9_.-])");
    }
    return s;
  }
  std::string string(const char* key, const std::string& fallback) const {
    return has(key) ? string(key) : fallback;
  }
  bool boolean(const char* key, bool fallback) const {
    const int type = lua_getfield_raw(key);
    const bool v = lua_toboolean(L_, -1);
    lua_pop(L_, 1);
    if (type == LUA_TNIL) return fallback;
    if (type != LUA_TBOOLEAN) throw ScriptError(what_ + ": '" + key + "' must be a boolean");
    return v;
  }
  /// A list of numbers under `key` (at stack top afterwards nothing is left).
  std::vector<double> numbers(const char* key) const {
    std::vector<double> out;
    if (lua_getfield_raw(key) != LUA_TTABLE) {
      lua_pop(L_, 1);
      throw ScriptError(what_ + ": '" + key + "' must be a list of numbers");
    }
    out = read_numbers(-1, key);
    lua_pop(L_, 1);
    return out;
  }
  /// A table of 1 to `limit` entries name = finite number under `key` (names of the model
  /// format), sorted by name.
  std::vector<std::pair<std::string, double>> named_numbers(const char* key, std::size_t limit) const {
    push_field(key, LUA_TTABLE, "a table of name = number");
    std::vector<std::pair<std::string, double>> out;
    std::string problem;
    lua_pushnil(L_);
    while (problem.empty() && lua_next(L_, -2) != 0) {
      std::size_t len = 0;
      const char* text = lua_type(L_, -2) == LUA_TSTRING ? lua_tolstring(L_, -2, &len) : nullptr;
      const std::string name = text ? std::string(text, len) : std::string();
      const double v = lua_tonumber(L_, -1);
      if (!text || !is_model_name(name)) {
        problem = "keys must be names (1 to 256 of [A-Za-z0-9_.-])";
      } else if (lua_type(L_, -1) != LUA_TNUMBER || !std::isfinite(v)) {
        problem = fsrl::escape_text(name, 48) + " must be a finite number";
      } else if (out.size() >= limit) {
        problem = "more than " + std::to_string(limit) + " entries";
      } else {
        out.emplace_back(name, v);
      }
      lua_pop(L_, 1);
    }
    if (!problem.empty()) lua_pop(L_, 1);  // the key lua_next left
    lua_pop(L_, 1);
    if (problem.empty() && out.empty()) problem = "no entries";
    if (!problem.empty()) throw ScriptError(what_ + ": " + key + ": " + problem);
    std::sort(out.begin(), out.end());
    return out;
  }
  /// A list of 1 to `limit` names of the model format under `key`.
  std::vector<std::string> names(const char* key, std::size_t limit) const {
    push_field(key, LUA_TTABLE, "a list of names");
    const auto n = lua_rawlen(L_, -1);
    if (n == 0 || n > limit) {
      lua_pop(L_, 1);
      throw ScriptError(what_ + ": '" + key + "' lists " + std::to_string(n) + " names, expected 1 to " +
                        std::to_string(limit));
    }
    std::vector<std::string> out;
    for (lua_Integer i = 1; i <= static_cast<lua_Integer>(n); ++i) {
      std::size_t len = 0;
      const char* text = lua_rawgeti(L_, -1, i) == LUA_TSTRING ? lua_tolstring(L_, -1, &len) : nullptr;
      std::string s = text ? std::string(text, len) : std::string();
      lua_pop(L_, 1);
      if (!text || !is_model_name(s)) {
        lua_pop(L_, 1);
        throw ScriptError(what_ + ": " + key + "[" + std::to_string(i) + "] must be a name (1 to 256 of "
                          "[A-Za-z0-9_.-])" + (text ? ", got '" + fsrl::escape_text(s, 48) + "'" : ""));
      }
      out.push_back(std::move(s));
    }
    lua_pop(L_, 1);
    return out;
  }
  /// At most `limit` finite numbers (the limit is checked before anything is copied).
  std::vector<double> read_numbers(int index, const std::string& key,
                                   std::size_t limit = kMaxActions) const {
    std::vector<double> out;
    if (lua_rawlen(L_, index) > limit) {
      throw ScriptError(what_ + ": " + key + " lists " + std::to_string(lua_rawlen(L_, index)) +
                               " values, more than the limit of " + std::to_string(limit));
    }
    const auto n = static_cast<lua_Integer>(lua_rawlen(L_, index));
    for (lua_Integer i = 1; i <= n; ++i) {
      const int type = lua_rawgeti(L_, index, i);
      const double v = lua_tonumber(L_, -1);
      lua_pop(L_, 1);
      if (type != LUA_TNUMBER || !std::isfinite(v)) {
        throw ScriptError(what_ + ": " + key + "[" + std::to_string(i) +
                                 "] must be a finite number");
      }
      out.push_back(v);
    }
    return out;
  }

 private:
  int lua_getfield_raw(const char* key) const {
    lua_pushstring(L_, key);
    return lua_rawget(L_, 1);
  }
  // Pushes the field `key`, which must be of Lua type `type` (`name` in the error), or throws
  // naming it missing or of the wrong type (the stack as it was).
  void push_field(const char* key, int type, const char* name) const {
    if (lua_getfield_raw(key) == type) return;
    const bool missing = lua_isnil(L_, -1);
    const std::string got = luaL_typename(L_, -1);
    lua_pop(L_, 1);
    throw ScriptError(what_ + ": " + (missing ? "missing key '" + std::string(key) + "'"
                                                     : "'" + std::string(key) + "' must be " +
                                                           name + ", got " + got));
  }
  lua_State* L_;
  std::string what_;
  std::vector<std::string> known_;
};

// Runs `body(line)` for a declaration function; a C++ error becomes a Lua error at the
// caller's file and line. No C++ object with a destructor is alive when Lua unwinds.
template <class Body>
int declaration(lua_State* L, Body&& body) {
  char error[1024] = {0};
  int results = 0;
  {
    Sandbox::HostScope host(L);  // raw accesses whose allocations the cap does not refuse
    lua_Debug ar;
    int line = 0;
    if (lua_getstack(L, 1, &ar) && lua_getinfo(L, "l", &ar)) line = ar.currentline;
    try {
      results = body(line);
    } catch (const std::exception& e) {
      std::snprintf(error, sizeof error, "%s", e.what());
    }
  }
  if (error[0]) return luaL_error(L, "%s", error);
  return results;
}

Scenario::Declarations& decl_of(lua_State* L) {
  return *static_cast<Scenario::Declarations*>(lua_touserdata(L, lua_upvalueindex(1)));
}

int decl_scenario(lua_State* L) {
  return declaration(L, [L](int line) {
    auto& d = decl_of(L);
    DeclTable t(L, "scenario", {"name", "environment", "decision", "summary", "world"});
    d.once("scenario", line);
    d.spec->name = t.string("name");
    d.spec->environment = t.string("environment");
    d.spec->summary = t.string("summary", "");  // clean text of bounded size, as every string
    if (t.has("decision")) {
      lua_pushliteral(L, "decision");
      const int type = lua_rawget(L, 1);
      lua_pop(L, 1);
      if (type == LUA_TSTRING) {
        if (t.string("decision") != "half_step") {
          throw ScriptError("scenario: decision must be \"half_step\" or a period in seconds");
        }
        d.spec->decision_period = 0;
      } else {
        const double p = t.number("decision");
        if (!(p > 0 && p <= 60)) throw ScriptError("scenario: decision period must be in (0, 60] s");
        d.spec->decision_period = p;
      }
    }
    if (t.has("world")) d.spec->world = t.named_numbers("world", kMaxDeclarations);
    return 0;
  });
}

int decl_basis(lua_State* L) {
  return declaration(L, [L](int line) {
    auto& d = decl_of(L);
    DeclTable t(L, "basis", {"kernel", "sigma", "width", "normalised"});
    d.once("basis", line);
    BasisSpec& b = d.spec->basis;
    b.kernel = t.string("kernel", b.kernel);
    b.sigma = t.number("sigma", b.sigma);
    b.width = t.number("width", b.width);
    b.normalised = t.boolean("normalised", b.normalised);
    if (!(b.sigma > 0) || !(b.width > 0)) throw ScriptError("basis: sigma and width must be > 0");
    return 0;
  });
}

int decl_noise(lua_State* L) {
  return declaration(L, [L](int line) {
    auto& d = decl_of(L);
    DeclTable t(L, "noise", {"walk", "walk_sd", "perception"});
    d.once("noise", line);
    ScenarioSpec::Noise& n = d.spec->noise;
    n.perception = t.number("perception", 0);
    if (!(n.perception >= 0 && n.perception < 0.5)) throw ScriptError("noise: perception must be in [0, 0.5)");
    if (!t.has("walk")) {
      if (t.has("walk_sd")) throw ScriptError("noise: walk_sd without walk (the bound per agent)");
      return 0;
    }
    n.walk = t.named_numbers("walk", kMaxDeclarations);
    for (const auto& [agent, bound] : n.walk) {
      if (!(bound > 0 && bound < 1)) {
        throw ScriptError("noise: walk." + agent + " must be in (0, 1) (a relative bound)");
      }
    }
    n.walk_sd = t.number("walk_sd");
    if (!(n.walk_sd > 0 && n.walk_sd <= 10)) throw ScriptError("noise: walk_sd must be in (0, 10]");
    return 0;
  });
}

int decl_actuation(lua_State* L) {
  return declaration(L, [L](int line) {
    auto& d = decl_of(L);
    DeclTable t(L, "actuation", {"max_change"});
    d.once("actuation", line);
    auto& limits = d.spec->actuation.max_change;
    limits = t.named_numbers("max_change", kMaxDeclarations);  // at least one entry
    for (const auto& [agent, limit] : limits) {
      if (!(limit > 0 && limit <= 1e9)) {
        throw ScriptError("actuation: max_change." + agent + " must be in (0, 1e9] (the agent's unit per step)");
      }
    }
    return 0;
  });
}

int decl_learning(lua_State* L) {
  return declaration(L, [L](int line) {
    auto& d = decl_of(L);
    DeclTable t(L, "learning",
                {"alpha", "gamma", "lambda", "selection", "epsilon", "temperature", "temperature_floor",
                 "decay", "epsilon_factor", "traces", "trace_features", "trace_cutoff",
                 "bootstrap_at_terminal", "bootstrap_at_cap", "greedy_ties", "coordination", "initial_q", "episodes"});
    d.once("learning", line);
    LearningParams& p = d.spec->learning;
    p.alpha = t.number("alpha", p.alpha);
    p.gamma = t.number("gamma", p.gamma);
    p.lambda = t.number("lambda", p.lambda);
    const std::string selection = t.string("selection", "epsilon_greedy");
    if (selection == "softmax") {
      p.selection = LearningParams::Selection::kSoftmax;
      if (t.has("epsilon")) {
        throw ScriptError("learning: epsilon is epsilon-greedy's rate; with selection = \"softmax\" "
                          "give temperature (and temperature_floor)");
      }
      p.temperature = t.number("temperature");
      p.temperature_floor = t.number("temperature_floor", p.temperature_floor);
    } else if (selection == "epsilon_greedy") {
      if (t.has("temperature") || t.has("temperature_floor")) {
        throw ScriptError("learning: temperature and temperature_floor are softmax's; give "
                          "selection = \"softmax\" to use them");
      }
    } else {
      throw ScriptError("learning: selection must be \"epsilon_greedy\" or \"softmax\"");
    }
    p.epsilon = t.number("epsilon", p.epsilon);
    if (t.has("epsilon_factor")) {
      if (t.has("decay")) {
        throw ScriptError("learning: decay (epsilon * exp(-decay * episode / episodes)) and "
                          "epsilon_factor (epsilon * epsilon_factor^episode) are two schedules: "
                          "give one");
      }
      p.exploration = LearningParams::Exploration::kGeometric;
      p.epsilon_factor = t.number("epsilon_factor");
    }
    p.decay = t.number("decay", p.decay);
    p.bootstrap_at_terminal = t.boolean("bootstrap_at_terminal", p.bootstrap_at_terminal);
    p.bootstrap_at_cap = t.boolean("bootstrap_at_cap", p.bootstrap_at_cap);
    const std::string ties = t.string("greedy_ties", "lowest");
    if (ties != "lowest" && ties != "random") {
      throw ScriptError("learning: greedy_ties must be \"lowest\" or \"random\"");
    }
    p.random_greedy_ties = ties == "random";
    const std::string coordination = t.string("coordination", "independent");
    if (coordination == "independent") {
      p.coordination = LearningParams::Coordination::kIndependent;
    } else if (coordination == "frequency_adjusted") {
      p.coordination = LearningParams::Coordination::kFrequencyAdjusted;
    } else {
      throw ScriptError("learning: coordination must be \"independent\" or \"frequency_adjusted\"");
    }
    const std::string trace_features = t.string("trace_features", "as_q");
    if (trace_features == "as_q") {
      p.trace_features = LearningParams::TraceFeatures::kAsQ;
    } else if (trace_features == "unnormalised") {
      p.trace_features = LearningParams::TraceFeatures::kUnnormalised;
    } else {
      throw ScriptError("learning: trace_features must be \"as_q\" or \"unnormalised\"");
    }
    p.trace_cutoff = t.number("trace_cutoff", p.trace_cutoff);
    p.initial_q = t.number("initial_q", p.initial_q);
    if (t.has("episodes")) p.episodes = t.integer("episodes", 1);
    const std::string traces = t.string("traces", "replacing");
    if (traces == "replacing") {
      p.traces = LearningParams::Traces::kReplacing;
    } else if (traces == "accumulating") {
      p.traces = LearningParams::Traces::kAccumulating;
    } else if (traces == "true_online") {
      p.traces = LearningParams::Traces::kTrueOnline;
    } else {
      throw ScriptError("learning: traces must be \"replacing\", \"accumulating\" or \"true_online\"");
    }
    try {
      validate(p);  // the ranges are the core's (fsrl/learning/problem.h)
    } catch (const Error& e) {
      throw ScriptError(e.what());
    }
    return 0;
  });
}

int decl_continuous(lua_State* L) {
  return declaration(L, [L](int line) {
    DeclTable t(L, "continuous", {"name", "unit", "min", "max", "cores"});
    Scenario::Declarations::Item item{"continuous", line, {}, {}, {}};
    item.dim.name = t.name();
    item.dim.unit = t.string("unit", "");
    item.dim.kind = StateDim::Kind::kContinuous;
    item.dim.min = t.number("min");
    item.dim.max = t.number("max");
    item.dim.count = static_cast<std::int32_t>(t.integer("cores", 2));
    if (!(item.dim.max > item.dim.min)) throw ScriptError("continuous: max must exceed min");
    return decl_of(L).push_marker(L, std::move(item));
  });
}

int decl_discrete(lua_State* L) {
  return declaration(L, [L](int line) {
    DeclTable t(L, "discrete", {"name", "values"});
    Scenario::Declarations::Item item{"discrete", line, {}, {}, {}};
    item.dim.name = t.name();
    item.dim.kind = StateDim::Kind::kDiscrete;
    item.dim.count = static_cast<std::int32_t>(t.integer("values", 1));
    item.dim.min = 0;
    item.dim.max = item.dim.count - 1;
    return decl_of(L).push_marker(L, std::move(item));
  });
}

int decl_agent(lua_State* L) {
  return declaration(L, [L](int line) {
    DeclTable t(L, "agent", {"name", "unit", "min", "max", "count", "values", "observes"});
    Scenario::Declarations::Item item{"agent", line, {}, {}, {}};
    item.action.name = t.name();
    item.action.unit = t.string("unit", "");
    if (t.has("observes")) item.action.observes = t.names("observes", kMaxStateDims);
    if (t.has("values")) {
      if (t.has("min") || t.has("max") || t.has("count")) {
        throw ScriptError("agent: give either values or min, max and count");
      }
      item.action.values = t.numbers("values");
    } else {
      const double lo = t.number("min"), hi = t.number("max");
      const auto n = t.integer("count", 1);
      if (n > 1 && !(hi > lo)) throw ScriptError("agent: max must exceed min");
      if (static_cast<std::size_t>(n) > kMaxActions) {
        throw ScriptError("agent: count = " + std::to_string(n) + " is more than the limit of " +
                                 std::to_string(kMaxActions) + " actions");
      }
      for (std::int64_t i = 0; i < n; ++i) {
        item.action.values.push_back(n == 1 ? lo : lo + (hi - lo) * static_cast<double>(i) /
                                                            static_cast<double>(n - 1));
      }
    }
    if (item.action.values.empty()) throw ScriptError("agent: no action values");
    return decl_of(L).push_marker(L, std::move(item));
  });
}

int decl_metric(lua_State* L) {
  return declaration(L, [L](int line) {
    DeclTable t(L, "metric", {"name", "unit", "summary"});
    Scenario::Declarations::Item item{"metric", line, {}, {}, {}};
    item.metric.name = t.name();
    item.metric.unit = t.string("unit", "");
    const std::string summary = t.string("summary", "mean");
    if (summary == "rate") {
      item.metric.summary = MetricSpec::Summary::kRate;
    } else if (summary != "mean") {
      throw ScriptError("metric: summary must be \"mean\" or \"rate\"");
    }
    return decl_of(L).push_marker(L, std::move(item));
  });
}

// The scenario's metrics, and what ranks, heads and marks success (names of these metrics or of
// the environment's: bind() checks those against the environment).
int decl_metrics(lua_State* L) {
  return declaration(L, [L](int line) {
    auto& d = decl_of(L);
    DeclTable t(L, "metrics", {"score", "headline", "success"}, true);
    d.once("metrics", line);
    std::set<std::string> names;
    if (lua_rawlen(L, 1) > 0) {
      for (const auto* item : d.listed(L, "metrics", {"metric"})) {
        if (!names.insert(item->metric.name).second) {
          throw ScriptError("metrics: '" + item->metric.name + "' is declared twice");
        }
        d.spec->metrics.push_back(item->metric);
      }
    }
    if (t.has("score")) d.spec->score_metrics = t.names("score", kMaxDeclarations);
    if (t.has("headline")) d.spec->headline_metrics = t.names("headline", kMaxDeclarations);
    if (t.has("success")) {
      d.spec->success_metric = t.string("success");
      if (!is_model_name(d.spec->success_metric)) throw ScriptError("metrics: success must name a metric");
    }
    d.spec->declares_ranking = t.has("score") || t.has("headline") || t.has("success");
    if (d.spec->metrics.empty() && !d.spec->declares_ranking) {
      throw ScriptError("metrics lists nothing: declare metric { ... } entries, score, headline or success");
    }
    return 0;
  });
}

int decl_state(lua_State* L) {
  return declaration(L, [L](int line) {
    auto& d = decl_of(L);
    DeclTable t(L, "state", {}, true);
    d.once("state", line);
    for (const auto* item : d.listed(L, "state", {"continuous", "discrete"})) {
      d.spec->state.push_back(item->dim);
    }
    try {
      validate_state_space(d.spec->state);
    } catch (const fsrl::Error& e) {
      throw ScriptError(std::string("state: ") + e.what());
    }
    d.check_budget("state");
    return 0;
  });
}

int decl_agents(lua_State* L) {
  return declaration(L, [L](int line) {
    auto& d = decl_of(L);
    DeclTable t(L, "agents", {"decomposition", "joint"}, true);
    d.once("agents", line);
    const std::string dec = t.string("decomposition", "decentralized");
    if (dec != "decentralized" && dec != "centralized") {
      throw ScriptError("agents: decomposition must be \"decentralized\" or \"centralized\"");
    }
    d.spec->centralized = dec == "centralized";
    std::set<std::string> names;
    for (const auto* item : d.listed(L, "agents", {"agent"})) {
      if (!names.insert(item->action.name).second) {
        throw ScriptError("agents: '" + item->action.name + "' is declared twice");
      }
      if (d.spec->centralized && !item->action.observes.empty()) {
        throw ScriptError("agents: agent '" + item->action.name +
                          "' observes some dimensions, but a centralized agent observes them all");
      }
      d.spec->actions.push_back(item->action);
    }
    if (t.has("joint")) {
      if (!d.spec->centralized) throw ScriptError("agents: joint needs decomposition = \"centralized\"");
      lua_pushliteral(L, "joint");
      if (lua_rawget(L, 1) != LUA_TTABLE) {
        lua_pop(L, 1);
        throw ScriptError("agents: joint must be a list of rows");
      }
      if (lua_rawlen(L, -1) > kMaxJointActions) {
        const auto rows = lua_rawlen(L, -1);
        lua_pop(L, 1);
        throw ScriptError("agents: joint lists " + std::to_string(rows) +
                                 " rows, more than the limit of " + std::to_string(kMaxJointActions));
      }
      const auto n = static_cast<lua_Integer>(lua_rawlen(L, -1));
      for (lua_Integer i = 1; i <= n; ++i) {
        lua_rawgeti(L, -1, i);
        const bool table = lua_istable(L, -1);
        std::vector<double> row;
        if (table) row = t.read_numbers(-1, "joint[" + std::to_string(i) + "]");
        lua_pop(L, 1);
        if (!table || row.size() != d.spec->actions.size()) {
          lua_pop(L, 1);
          throw ScriptError("agents: joint[" + std::to_string(i) + "] must list one value per agent (" +
                                   std::to_string(d.spec->actions.size()) + ")");
        }
        d.spec->joint_actions.push_back(std::move(row));
      }
      lua_pop(L, 1);
      if (d.spec->joint_actions.empty()) throw ScriptError("agents: joint is empty");
    }
    d.check_budget("agents");
    return 0;
  });
}

}  // namespace

void install_declarations(lua_State* L, int env, Scenario::Declarations* decl) {
  const std::pair<const char*, lua_CFunction> functions[] = {
      {"scenario", decl_scenario}, {"basis", decl_basis},       {"learning", decl_learning},
      {"state", decl_state},       {"agents", decl_agents},     {"continuous", decl_continuous},
      {"discrete", decl_discrete}, {"agent", decl_agent},       {"metrics", decl_metrics},
      {"metric", decl_metric},     {"noise", decl_noise},
      {"actuation", decl_actuation}};
  for (const auto& [name, fn] : functions) {
    lua_pushlightuserdata(L, decl);
    lua_pushcclosure(L, fn, 1);
    lua_pushstring(L, name);
    lua_insert(L, -2);
    lua_rawset(L, env);  // the environment refuses new names through __newindex
  }
}

}  // namespace fsrl::trainer
