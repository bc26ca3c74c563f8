#include "fsrl/trainer/scenario.h"

#include <lua.hpp>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <optional>
#include <set>
#include <sstream>

#include "fsrl/error.h"
#include "fsrl/text.h"
#include "fsrl/trainer/lua_table.h"

namespace fsrl::trainer {
namespace {

constexpr const char* kMarker = "fsrl_declaration";

std::string list(const std::vector<std::string>& names) {
  std::string s;
  for (const auto& n : names) s += (s.empty() ? "" : ", ") + n;
  return s;
}

// The table argument of a declaration function, read strictly (raw accesses only).
class DeclTable {
 public:
  DeclTable(lua_State* L, const std::string& what, std::vector<std::string> known,
            bool list_allowed = false)
      : L_(L), what_(what), known_(std::move(known)) {
    if (!lua_istable(L, 1) || lua_gettop(L) != 1) {
      throw std::runtime_error(what + " takes one table: " + what + " { ... }");
    }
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
          throw std::runtime_error(what + ": unknown key '" + shown + "' (expected: " +
                                   list(known_) + ")");
        }
      } else if (!(list_allowed && lua_isinteger(L, -1))) {
        lua_pop(L, 1);
        throw std::runtime_error(what + ": unexpected non-name key");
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
    if (!std::isfinite(v)) throw std::runtime_error(what_ + ": '" + key + "' must be finite");
    return v;
  }
  double number(const char* key, double fallback) const {
    return has(key) ? number(key) : fallback;
  }
  std::int64_t integer(const char* key, std::int64_t lo) const {
    const double v = number(key);
    if (v != std::floor(v) || v < static_cast<double>(lo) || v > 1e9) {
      throw std::runtime_error(what_ + ": '" + key + "' must be an integer >= " +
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
      throw std::runtime_error(what_ + ": '" + key + "' is " + std::to_string(len) +
                               " bytes long, more than the limit of " +
                               std::to_string(kMaxStringLength));
    }
    std::string s(text, len);
    lua_pop(L_, 1);
    if (const std::string problem = fsrl::text_problem(s); !problem.empty()) {
      throw std::runtime_error(what_ + ": '" + key + "' is not clean text: " + problem + " ('" +
                               fsrl::escape_text(s, 48) + "')");
    }
    return s;
  }
  /// A name that goes into the model file as a state dimension or agent: the format's rule.
  std::string name() const {
    std::string s = string("name");
    if (!is_model_name(s)) {
      throw std::runtime_error(what_ + ": name '" + fsrl::escape_text(s, 48) +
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
    if (type != LUA_TBOOLEAN) throw std::runtime_error(what_ + ": '" + key + "' must be a boolean");
    return v;
  }
  /// A list of numbers under `key` (at stack top afterwards nothing is left).
  std::vector<double> numbers(const char* key) const {
    std::vector<double> out;
    if (lua_getfield_raw(key) != LUA_TTABLE) {
      lua_pop(L_, 1);
      throw std::runtime_error(what_ + ": '" + key + "' must be a list of numbers");
    }
    out = read_numbers(-1, key);
    lua_pop(L_, 1);
    return out;
  }
  /// At most `limit` finite numbers (the limit is checked before anything is copied).
  std::vector<double> read_numbers(int index, const std::string& key,
                                   std::size_t limit = kMaxActions) const {
    std::vector<double> out;
    if (lua_rawlen(L_, index) > limit) {
      throw std::runtime_error(what_ + ": " + key + " lists " + std::to_string(lua_rawlen(L_, index)) +
                               " values, more than the limit of " + std::to_string(limit));
    }
    const auto n = static_cast<lua_Integer>(lua_rawlen(L_, index));
    for (lua_Integer i = 1; i <= n; ++i) {
      const int type = lua_rawgeti(L_, index, i);
      const double v = lua_tonumber(L_, -1);
      lua_pop(L_, 1);
      if (type != LUA_TNUMBER || !std::isfinite(v)) {
        throw std::runtime_error(what_ + ": " + key + "[" + std::to_string(i) +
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
    throw std::runtime_error(what_ + ": " + (missing ? "missing key '" + std::string(key) + "'"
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

}  // namespace

struct Scenario::Declarations {
  struct Item {
    std::string kind;  // "continuous", "discrete", "agent"
    int line = 0;
    StateDim dim;
    ActionDim action;
  };
  ScenarioSpec* spec = nullptr;
  std::vector<Item> items;
  std::map<std::string, int> declared;  // section -> line

  void once(const std::string& section, int line) {
    auto [it, fresh] = declared.emplace(section, line);
    if (!fresh) {
      throw std::runtime_error(section + " already declared at line " +
                               std::to_string(it->second));
    }
  }
  int push_marker(lua_State* L, Item item) {
    if (items.size() >= kMaxDeclarations) {
      throw std::runtime_error(item.kind + ": more than " + std::to_string(kMaxDeclarations) +
                               " continuous, discrete and agent declarations");
    }
    items.push_back(std::move(item));
    lua_createtable(L, 0, 1);
    lua_pushinteger(L, static_cast<lua_Integer>(items.size()));
    lua_setfield(L, -2, kMarker);
    return 1;
  }
  // Once state and agents are both declared: the model's size from the declarations, before
  // anything is allocated from them (the learner needs about 8 bytes per weight).
  void check_budget(const std::string& section) const {
    if (!declared.count("state") || !declared.count("agents")) return;
    std::size_t features = 1;
    for (const auto& d : spec->state) features *= static_cast<std::size_t>(d.count);  // <= 2^24
    std::size_t actions = 0;
    std::string how;
    if (!spec->centralized) {
      for (const auto& a : spec->actions) actions += a.values.size();
      how = "the agents' actions together";
    } else if (!spec->joint_actions.empty()) {
      actions = spec->joint_actions.size();
      how = "joint rows";
    } else {
      actions = 1;
      for (const auto& a : spec->actions) {
        if (a.values.size() > kMaxJointActions / actions) {
          throw std::runtime_error(section + ": a centralized agent over the product of the agents' "
                                   "actions would have more than " +
                                   std::to_string(kMaxJointActions) + " joint actions");
        }
        actions *= a.values.size();
      }
      how = "joint actions";
    }
    if (actions > kMaxWeights / features) {
      throw std::runtime_error(section + ": the model would have " + std::to_string(features) +
                               " features (state at line " + std::to_string(declared.at("state")) +
                               ") x " + std::to_string(actions) + " actions (" + how + ", agents at line " +
                               std::to_string(declared.at("agents")) + ") = " +
                               std::to_string(features * actions) + " weights, more than the limit of " +
                               std::to_string(kMaxWeights) + " (1 GiB of float32)");
    }
  }
  // The items listed in the array part of the argument, of the given kinds.
  std::vector<const Item*> listed(lua_State* L, const std::string& section,
                                  const std::set<std::string>& kinds) {
    std::vector<const Item*> out;
    const auto n = static_cast<lua_Integer>(lua_rawlen(L, 1));
    for (lua_Integer i = 1; i <= n; ++i) {
      lua_rawgeti(L, 1, i);
      lua_Integer id = 0;
      if (lua_istable(L, -1)) {
        lua_pushstring(L, kMarker);
        lua_rawget(L, -2);
        id = lua_isinteger(L, -1) ? lua_tointeger(L, -1) : 0;
        lua_pop(L, 1);
      }
      lua_pop(L, 1);
      if (id < 1 || id > static_cast<lua_Integer>(items.size()) ||
          !kinds.count(items[static_cast<std::size_t>(id - 1)].kind)) {
        std::string names;
        for (const auto& k : kinds) names += (names.empty() ? "" : " or ") + k + " { ... }";
        throw std::runtime_error(section + "[" + std::to_string(i) + "] must be " + names);
      }
      out.push_back(&items[static_cast<std::size_t>(id - 1)]);
    }
    if (out.empty()) throw std::runtime_error(section + " lists nothing");
    return out;
  }
};

namespace {

Scenario::Declarations& decl_of(lua_State* L) {
  return *static_cast<Scenario::Declarations*>(lua_touserdata(L, lua_upvalueindex(1)));
}

int decl_scenario(lua_State* L) {
  return declaration(L, [L](int line) {
    auto& d = decl_of(L);
    DeclTable t(L, "scenario", {"name", "environment", "decision"});
    d.once("scenario", line);
    d.spec->name = t.string("name");
    d.spec->environment = t.string("environment");
    if (t.has("decision")) {
      lua_pushliteral(L, "decision");
      const int type = lua_rawget(L, 1);
      lua_pop(L, 1);
      if (type == LUA_TSTRING) {
        if (t.string("decision") != "half_step") {
          throw std::runtime_error("scenario: decision must be \"half_step\" or a period in seconds");
        }
        d.spec->decision_period = 0;
      } else {
        const double p = t.number("decision");
        if (!(p > 0 && p <= 60)) throw std::runtime_error("scenario: decision period must be in (0, 60] s");
        d.spec->decision_period = p;
      }
    }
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
    if (!(b.sigma > 0) || !(b.width > 0)) throw std::runtime_error("basis: sigma and width must be > 0");
    return 0;
  });
}

int decl_learning(lua_State* L) {
  return declaration(L, [L](int line) {
    auto& d = decl_of(L);
    DeclTable t(L, "learning",
                {"alpha", "gamma", "lambda", "decay", "traces", "trace_cutoff", "episodes"});
    d.once("learning", line);
    LearningParams& p = d.spec->learning;
    p.alpha = t.number("alpha", p.alpha);
    p.gamma = t.number("gamma", p.gamma);
    p.lambda = t.number("lambda", p.lambda);
    p.decay = t.number("decay", p.decay);
    p.trace_cutoff = t.number("trace_cutoff", p.trace_cutoff);
    if (t.has("episodes")) p.episodes = t.integer("episodes", 1);
    const std::string traces = t.string("traces", "replacing");
    if (traces != "replacing" && traces != "accumulating") {
      throw std::runtime_error("learning: traces must be \"replacing\" or \"accumulating\"");
    }
    p.accumulating = traces == "accumulating";
    auto in01 = [](double v, const char* name, bool closed) {
      if (!(v > 0 && (closed ? v <= 1 : v < 1))) {
        throw std::runtime_error(std::string("learning: ") + name + " must be in (0, 1" +
                                 (closed ? "]" : ")"));
      }
    };
    in01(p.alpha, "alpha", true);
    in01(p.gamma, "gamma", true);
    in01(p.lambda, "lambda", true);
    in01(p.trace_cutoff, "trace_cutoff", false);
    if (!(p.decay >= 0)) throw std::runtime_error("learning: decay must be >= 0");
    return 0;
  });
}

int decl_continuous(lua_State* L) {
  return declaration(L, [L](int line) {
    DeclTable t(L, "continuous", {"name", "unit", "min", "max", "cores"});
    Scenario::Declarations::Item item{"continuous", line, {}, {}};
    item.dim.name = t.name();
    item.dim.unit = t.string("unit", "");
    item.dim.kind = StateDim::Kind::kContinuous;
    item.dim.min = t.number("min");
    item.dim.max = t.number("max");
    item.dim.count = static_cast<std::int32_t>(t.integer("cores", 2));
    if (!(item.dim.max > item.dim.min)) throw std::runtime_error("continuous: max must exceed min");
    return decl_of(L).push_marker(L, std::move(item));
  });
}

int decl_discrete(lua_State* L) {
  return declaration(L, [L](int line) {
    DeclTable t(L, "discrete", {"name", "values"});
    Scenario::Declarations::Item item{"discrete", line, {}, {}};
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
    DeclTable t(L, "agent", {"name", "unit", "min", "max", "count", "values"});
    Scenario::Declarations::Item item{"agent", line, {}, {}};
    item.action.name = t.name();
    item.action.unit = t.string("unit", "");
    if (t.has("values")) {
      if (t.has("min") || t.has("max") || t.has("count")) {
        throw std::runtime_error("agent: give either values or min, max and count");
      }
      item.action.values = t.numbers("values");
    } else {
      const double lo = t.number("min"), hi = t.number("max");
      const auto n = t.integer("count", 1);
      if (n > 1 && !(hi > lo)) throw std::runtime_error("agent: max must exceed min");
      if (static_cast<std::size_t>(n) > kMaxActions) {
        throw std::runtime_error("agent: count = " + std::to_string(n) + " is more than the limit of " +
                                 std::to_string(kMaxActions) + " actions");
      }
      for (std::int64_t i = 0; i < n; ++i) {
        item.action.values.push_back(n == 1 ? lo : lo + (hi - lo) * static_cast<double>(i) /
                                                            static_cast<double>(n - 1));
      }
    }
    if (item.action.values.empty()) throw std::runtime_error("agent: no action values");
    return decl_of(L).push_marker(L, std::move(item));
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
      throw std::runtime_error(std::string("state: ") + e.what());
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
      throw std::runtime_error("agents: decomposition must be \"decentralized\" or \"centralized\"");
    }
    d.spec->centralized = dec == "centralized";
    std::set<std::string> names;
    for (const auto* item : d.listed(L, "agents", {"agent"})) {
      if (!names.insert(item->action.name).second) {
        throw std::runtime_error("agents: '" + item->action.name + "' is declared twice");
      }
      d.spec->actions.push_back(item->action);
    }
    if (t.has("joint")) {
      if (!d.spec->centralized) throw std::runtime_error("agents: joint needs decomposition = \"centralized\"");
      lua_pushliteral(L, "joint");
      if (lua_rawget(L, 1) != LUA_TTABLE) {
        lua_pop(L, 1);
        throw std::runtime_error("agents: joint must be a list of rows");
      }
      if (lua_rawlen(L, -1) > kMaxJointActions) {
        const auto rows = lua_rawlen(L, -1);
        lua_pop(L, 1);
        throw std::runtime_error("agents: joint lists " + std::to_string(rows) +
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
          throw std::runtime_error("agents: joint[" + std::to_string(i) + "] must list one value per agent (" +
                                   std::to_string(d.spec->actions.size()) + ")");
        }
        d.spec->joint_actions.push_back(std::move(row));
      }
      lua_pop(L, 1);
      if (d.spec->joint_actions.empty()) throw std::runtime_error("agents: joint is empty");
    }
    d.check_budget("agents");
    return 0;
  });
}

// rng:uniform(lo, hi), rng:integer(lo, hi) (inclusive), rng:normal(mean, sd).
// The generator is bound only while reset runs: a handle kept for later refers to nothing.
Rng& rng_of(lua_State* L) {
  auto** p = static_cast<Rng**>(luaL_checkudata(L, 1, "fsrl.rng"));
  if (!*p) luaL_error(L, "rng: the generator is only usable while reset runs");
  return **p;
}

int rng_uniform(lua_State* L) {
  const double lo = luaL_optnumber(L, 2, 0), hi = luaL_optnumber(L, 3, 1);
  lua_pushnumber(L, rng_of(L).uniform(lo, hi));
  return 1;
}

// In unsigned arithmetic, where the span of [mininteger, maxinteger] does not overflow.
int rng_integer(lua_State* L) {
  const lua_Integer lo = luaL_checkinteger(L, 2), hi = luaL_checkinteger(L, 3);
  luaL_argcheck(L, hi >= lo, 3, "empty range");
  Rng& rng = rng_of(L);
  const std::uint64_t span = static_cast<std::uint64_t>(hi) - static_cast<std::uint64_t>(lo);
  const std::uint64_t offset = span == UINT64_MAX ? rng.bits() : rng.below(span + 1);
  lua_pushinteger(L, static_cast<lua_Integer>(static_cast<std::uint64_t>(lo) + offset));
  return 1;
}

int rng_normal(lua_State* L) {
  const double mean = luaL_optnumber(L, 2, 0), sd = luaL_optnumber(L, 3, 1);
  lua_pushnumber(L, mean + sd * rng_of(L).normal());
  return 1;
}

}  // namespace

std::string fnv1a_hex(const std::string& bytes) {
  std::uint64_t h = 0xcbf29ce484222325ULL;
  for (const unsigned char c : bytes) {
    h ^= c;
    h *= 0x100000001b3ULL;
  }
  char out[17];
  std::snprintf(out, sizeof out, "%016llx", static_cast<unsigned long long>(h));
  return out;
}

Scenario::~Scenario() = default;

std::unique_ptr<Scenario> Scenario::load(const std::string& path, const SandboxLimits& limits) {
  std::unique_ptr<Scenario> s(new Scenario());
  s->spec_.file = path;
  const std::string folder = std::filesystem::path(path).parent_path().string();
  s->sandbox_ = std::make_unique<Sandbox>(folder.empty() ? "." : folder, limits);
  s->decl_ = std::make_unique<Declarations>();
  s->decl_->spec = &s->spec_;
  lua_State* L = s->sandbox_->state();
  std::optional<Sandbox::HostScope> host(std::in_place, *s->sandbox_);
  s->sandbox_->push_env();
  const int env = lua_gettop(L);
  const std::pair<const char*, lua_CFunction> functions[] = {
      {"scenario", decl_scenario}, {"basis", decl_basis},       {"learning", decl_learning},
      {"state", decl_state},       {"agents", decl_agents},     {"continuous", decl_continuous},
      {"discrete", decl_discrete}, {"agent", decl_agent}};
  for (const auto& [name, fn] : functions) {
    lua_pushlightuserdata(L, s->decl_.get());
    lua_pushcclosure(L, fn, 1);
    lua_pushstring(L, name);
    lua_insert(L, -2);
    lua_rawset(L, env);  // the environment refuses new names through __newindex
  }
  lua_pop(L, 1);
  host.reset();  // the script's compilation and run are capped

  s->sandbox_->run_file(path);
  host.emplace(*s->sandbox_);

  for (const char* section : {"scenario", "state", "agents"}) {
    if (!s->decl_->declared.count(section)) {
      throw ScriptError(path + ": missing declaration '" + section + " { ... }'");
    }
  }
  // The four functions, each kept with where it is defined.
  s->sandbox_->push_env();
  int* refs[] = {&s->reset_, &s->features_, &s->reward_, &s->terminal_};
  const char* names[] = {"reset", "features", "reward", "terminal"};
  for (int i = 0; i < 4; ++i) {
    lua_pushstring(L, names[i]);
    if (lua_rawget(L, -2) != LUA_TFUNCTION) {
      const std::string got = luaL_typename(L, -1);
      lua_pop(L, 2);
      throw ScriptError(path + ": missing function '" + names[i] + "' (got " + got + ")");
    }
    lua_Debug ar;
    lua_pushvalue(L, -1);
    lua_getinfo(L, ">S", &ar);
    s->where_.push_back(std::string(ar.short_src) + ":" + std::to_string(ar.linedefined) + ": " +
                        names[i]);
    *refs[i] = luaL_ref(L, LUA_REGISTRYINDEX);
  }
  lua_pop(L, 1);
  // Reused tables: observation, event, world; the rng handle.
  for (int* ref : {&s->obs_, &s->event_, &s->world_}) {
    lua_newtable(L);
    *ref = luaL_ref(L, LUA_REGISTRYINDEX);
  }
  *static_cast<Rng**>(lua_newuserdata(L, sizeof(Rng*))) = nullptr;
  if (luaL_newmetatable(L, "fsrl.rng")) {
    lua_newtable(L);
    lua_pushcfunction(L, rng_uniform);
    lua_setfield(L, -2, "uniform");
    lua_pushcfunction(L, rng_integer);
    lua_setfield(L, -2, "integer");
    lua_pushcfunction(L, rng_normal);
    lua_setfield(L, -2, "normal");
    lua_setfield(L, -2, "__index");
    lua_pushliteral(L, "rng");
    lua_setfield(L, -2, "__metatable");
  }
  lua_setmetatable(L, -2);
  s->rng_ = luaL_ref(L, LUA_REGISTRYINDEX);
  s->spec_.hash = fnv1a_hex(s->sandbox_->sources());
  return s;
}

void Scenario::bind(const Environment& env) {
  const auto& outputs = env.outputs();
  auto line_of = [&](const std::string& name) {
    for (const auto& item : decl_->items) {
      if (item.kind == "agent" && item.action.name == name) return item.line;
    }
    return 0;
  };
  std::vector<ActionDim> ordered;
  for (const auto& out : outputs) {
    const ActionDim* found = nullptr;
    for (const auto& a : spec_.actions) found = a.name == out.name ? &a : found;
    if (!found) {
      throw ScriptError(spec_.file + ":" + std::to_string(decl_->declared["agents"]) +
                        ": agents: environment '" + spec_.environment + "' needs an agent '" +
                        out.name + "'");
    }
    ActionDim a = *found;
    bool known = false;
    std::string units;
    for (const auto& [unit, factor] : out.units) {
      units += (units.empty() ? "'" : ", '") + unit + "'";
      if (unit == a.unit) {
        a.to_si = factor;
        known = true;
      }
    }
    if (!known) {
      throw ScriptError(spec_.file + ":" + std::to_string(line_of(a.name)) + ": agent '" + a.name +
                        "': unit '" + a.unit + "' is not one of " + units);
    }
    ordered.push_back(std::move(a));
  }
  if (ordered.size() != spec_.actions.size()) {
    for (const auto& a : spec_.actions) {
      bool used = false;
      for (const auto& o : outputs) used = used || o.name == a.name;
      if (!used) {
        throw ScriptError(spec_.file + ":" + std::to_string(line_of(a.name)) + ": agent '" +
                          a.name + "': environment '" + spec_.environment + "' has no such output");
      }
    }
  }
  // Explicit joint rows follow the declared order: reorder them to the environment's.
  if (!spec_.joint_actions.empty()) {
    std::vector<std::vector<double>> rows;
    for (const auto& row : spec_.joint_actions) {
      std::vector<double> r;
      for (const auto& a : ordered) {
        for (std::size_t k = 0; k < spec_.actions.size(); ++k) {
          if (spec_.actions[k].name == a.name) r.push_back(row[k]);
        }
      }
      rows.push_back(std::move(r));
    }
    spec_.joint_actions = std::move(rows);
  }
  spec_.actions = std::move(ordered);
}

std::string Scenario::where(int ref, const char* name) const {
  const int refs[] = {reset_, features_, reward_, terminal_};
  for (int i = 0; i < 4; ++i) {
    if (refs[i] == ref) return where_[static_cast<std::size_t>(i)];
  }
  return name;
}

void Scenario::call_function(int ref, const char* name, int nargs) {
  lua_State* L = sandbox_->state();
  lua_rawgeti(L, LUA_REGISTRYINDEX, ref);
  lua_insert(L, -nargs - 1);
  const int base = lua_gettop(L) - nargs - 1;
  sandbox_->call(name, nargs, LUA_MULTRET);
  const int returned = lua_gettop(L) - base;
  if (returned != 1) {
    lua_settop(L, base);
    throw ScriptError(where(ref, name) + " returned " + std::to_string(returned) +
                      " values, expected 1");
  }
}

void Scenario::reset(Rng& rng, Environment& env) {
  lua_State* L = sandbox_->state();
  Sandbox::HostScope host(*sandbox_);
  const int top = lua_gettop(L);
  sandbox_->new_episode();
  lua_rawgeti(L, LUA_REGISTRYINDEX, rng_);
  Rng** bound = static_cast<Rng**>(lua_touserdata(L, -1));
  *bound = &rng;
  lua_rawgeti(L, LUA_REGISTRYINDEX, world_);
  {
    TableWriter w(L, -1);
    env.describe(w);
  }
  try {
    call_function(reset_, "reset", 2);
    *bound = nullptr;
    TableReader start(L, -1, where(reset_, "reset") + " returned");
    try {
      env.reset(start);
    } catch (const std::invalid_argument& e) {
      throw ScriptError(where(reset_, "reset") + " returned a start the environment refuses: " +
                        e.what());
    }
    start.finish();
  } catch (...) {
    *bound = nullptr;
    lua_settop(L, top);
    throw;
  }
  lua_settop(L, top);
}

void Scenario::observe(const Environment& env) {
  lua_State* L = sandbox_->state();
  Sandbox::HostScope host(*sandbox_);
  lua_rawgeti(L, LUA_REGISTRYINDEX, obs_);
  {
    TableWriter w(L, -1);
    env.observe(w);
  }
  lua_rawgeti(L, LUA_REGISTRYINDEX, event_);
  {
    TableWriter w(L, -1);
    env.events(w);
  }
  lua_pop(L, 2);
}

void Scenario::features(std::span<double> state) {
  lua_State* L = sandbox_->state();
  Sandbox::HostScope host(*sandbox_);
  const int top = lua_gettop(L);
  lua_rawgeti(L, LUA_REGISTRYINDEX, obs_);
  call_function(features_, "features", 1);
  auto fail = [&](const std::string& what) {
    lua_settop(L, top);
    throw ScriptError(where(features_, "features") + " returned " + what);
  };
  if (!lua_istable(L, -1)) fail(std::string("a ") + luaL_typename(L, -1) + ", expected a list of numbers");
  const std::size_t n = spec_.state.size();
  std::size_t entries = 0;
  lua_pushnil(L);
  while (lua_next(L, -2) != 0) {
    lua_pop(L, 1);
    ++entries;
  }
  if (entries != n || lua_rawlen(L, -1) != n) {
    fail(std::to_string(entries) + " entries, expected a list of " + std::to_string(n) + " (" +
         [&] {
           std::string names;
           for (const auto& d : spec_.state) names += (names.empty() ? "" : ", ") + d.name;
           return names;
         }() + ")");
  }
  for (std::size_t i = 0; i < n; ++i) {
    const int type = lua_rawgeti(L, -1, static_cast<lua_Integer>(i + 1));
    const double v = lua_tonumber(L, -1);
    lua_pop(L, 1);
    const StateDim& d = spec_.state[i];
    if (type != LUA_TNUMBER) fail(d.name + " = " + lua_typename(L, type) + ", expected a number");
    if (!std::isfinite(v)) fail(d.name + " = " + std::to_string(v) + ", expected a finite number");
    if (d.kind == StateDim::Kind::kDiscrete && (v != std::floor(v) || v < 0 || v >= d.count)) {
      std::ostringstream s;
      s << d.name << " = " << v << ", expected an integer in 0.." << d.count - 1;
      fail(s.str());
    }
    state[i] = v;
  }
  lua_settop(L, top);
}

double Scenario::reward() {
  lua_State* L = sandbox_->state();
  Sandbox::HostScope host(*sandbox_);
  const int top = lua_gettop(L);
  lua_rawgeti(L, LUA_REGISTRYINDEX, obs_);
  lua_rawgeti(L, LUA_REGISTRYINDEX, event_);
  call_function(reward_, "reward", 2);
  const bool number = lua_type(L, -1) == LUA_TNUMBER;
  const double r = lua_tonumber(L, -1);
  const std::string got = luaL_typename(L, -1);
  lua_settop(L, top);
  if (!number) throw ScriptError(where(reward_, "reward") + " returned a " + got + ", expected a number");
  if (!std::isfinite(r) || std::abs(r) > 1e9) {
    throw ScriptError(where(reward_, "reward") + " returned " + std::to_string(r) +
                      ", expected a finite number of magnitude at most 1e9");
  }
  return r;
}

bool Scenario::terminal() {
  lua_State* L = sandbox_->state();
  Sandbox::HostScope host(*sandbox_);
  const int top = lua_gettop(L);
  lua_rawgeti(L, LUA_REGISTRYINDEX, obs_);
  lua_rawgeti(L, LUA_REGISTRYINDEX, event_);
  call_function(terminal_, "terminal", 2);
  const bool boolean = lua_isboolean(L, -1);
  const bool v = lua_toboolean(L, -1);
  const std::string got = luaL_typename(L, -1);
  lua_settop(L, top);
  if (!boolean) {
    throw ScriptError(where(terminal_, "terminal") + " returned a " + got + ", expected a boolean");
  }
  return v;
}

}  // namespace fsrl::trainer
