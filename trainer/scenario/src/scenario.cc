#include "fsrl/scenario/scenario.h"

#include <lua.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <set>

#include "fsrl/error.h"
#include "fsrl/text.h"
#include "fsrl/scenario/lua_table.h"
#include "scenario_declarations.h"

namespace fsrl::trainer {
namespace {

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

// The script's oracle(obs, event) as evaluate's oracle: one candidate.
class ScriptedChooser final : public Chooser {
 public:
  explicit ScriptedChooser(Scenario& s) : s_(s) {}
  void begin(std::span<const double>, std::span<double> command) override { s_.oracle_command(command); }
  void next(std::span<const double>, std::span<const double>, Ending ending, std::span<double> command) override {
    if (ending == Ending::kNone) s_.oracle_command(command);
  }

 private:
  Scenario& s_;
};

class ScriptedOracle final : public Oracle {
 public:
  explicit ScriptedOracle(Scenario& s) : s_(s) {}
  std::unique_ptr<Chooser> candidate(int index, const std::vector<CommandRange>&) const override {
    return index == 0 ? std::make_unique<ScriptedChooser>(s_) : nullptr;
  }

 private:
  Scenario& s_;
};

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

std::unique_ptr<Scenario> Scenario::load(const std::string& path, const SandboxLimits& limits,
                                         const std::vector<std::string>& overrides) {
  std::unique_ptr<Scenario> s(new Scenario());
  s->spec_.file = path;
  s->spec_.overrides = overrides;
  const std::string folder = std::filesystem::path(path).parent_path().string();
  s->sandbox_ = std::make_unique<Sandbox>(folder.empty() ? "." : folder, limits);
  s->decl_ = std::make_unique<Declarations>();
  s->decl_->spec = &s->spec_;
  for (const std::string& o : overrides) {
    const std::size_t dot = o.find('.'), eq = o.find('=');
    const std::string shown = fsrl::escape_text(o, 80);
    if (dot == std::string::npos || eq == std::string::npos || dot > eq || dot == 0 || eq == dot + 1) {
      throw ScriptError("--set " + shown + ": expected SECTION.KEY=VALUE (e.g. learning.alpha=0.2)");
    }
    const std::string section = o.substr(0, dot), key = o.substr(dot + 1, eq - dot - 1);
    if (section != "scenario" && section != "basis" && section != "learning" && section != "noise") {
      throw ScriptError("--set " + shown + ": only the keys of scenario, basis, learning and noise can be set");
    }
    if (!fsrl::text_problem(o).empty()) throw ScriptError("--set " + shown + ": not clean text");
    s->decl_->overrides[section].emplace_back(key, o.substr(eq + 1));
  }
  lua_State* L = s->sandbox_->state();
  std::optional<Sandbox::HostScope> host(std::in_place, *s->sandbox_);
  s->sandbox_->push_env();
  const int env = lua_gettop(L);
  install_declarations(L, env, s->decl_.get());
  lua_pop(L, 1);
  host.reset();  // the script's compilation and run are capped

  s->sandbox_->run_file(path);
  host.emplace(*s->sandbox_);

  for (const char* section : {"scenario", "state", "agents"}) {
    if (!s->decl_->declared.count(section)) {
      throw ScriptError(path + ": missing declaration '" + section + " { ... }'");
    }
  }
  for (const auto& [section, keys] : s->decl_->overrides) {
    if (!s->decl_->overridden.count(section)) {
      throw ScriptError(path + ": --set " + section + "." + keys.front().first + ": the scenario declares no " +
                        section + " { ... } to set it in");
    }
  }
  s->check_observes();
  auto check_agent = [&](const std::string& agent, const char* section, const char* key) {
    for (const auto& a : s->spec_.actions) {
      if (a.name == agent) return;
    }
    throw ScriptError(path + ":" + std::to_string(s->decl_->declared[section]) + ": " + section + ": " + key +
                      "." + agent + " names no agent (" + s->agent_names() + ")");
  };
  for (const auto& [agent, bound] : s->spec_.noise.walk) check_agent(agent, "noise", "walk");
  for (const auto& [agent, limit] : s->spec_.actuation.max_change) check_agent(agent, "actuation", "max_change");
  // The four functions, each kept with where it is defined; the optional ones after them.
  s->sandbox_->push_env();
  auto keep = [&](int& ref, const char* name) {
    lua_Debug ar;
    lua_pushvalue(L, -1);
    lua_getinfo(L, ">S", &ar);
    ref = luaL_ref(L, LUA_REGISTRYINDEX);
    s->where_[ref] = std::string(ar.short_src) + ":" + std::to_string(ar.linedefined) + ": " + name;
  };
  int* refs[] = {&s->reset_, &s->features_, &s->reward_, &s->terminal_};
  const char* names[] = {"reset", "features", "reward", "terminal"};
  for (int i = 0; i < 4; ++i) {
    lua_pushstring(L, names[i]);
    if (lua_rawget(L, -2) != LUA_TFUNCTION) {
      const std::string got = luaL_typename(L, -1);
      lua_pop(L, 2);
      throw ScriptError(path + ": missing function '" + names[i] + "' (got " + got + ")");
    }
    keep(*refs[i], names[i]);
  }
  // episode_metrics: with declared metrics, and only then.
  lua_pushliteral(L, "episode_metrics");
  const int metrics_type = lua_rawget(L, -2);
  if (!s->spec_.metrics.empty() && metrics_type != LUA_TFUNCTION) {
    const std::string got = luaL_typename(L, -1);
    lua_pop(L, 2);
    throw ScriptError(path + ": metrics at line " + std::to_string(s->decl_->declared["metrics"]) +
                      " declares metrics, but there is no function 'episode_metrics' (got " + got + ")");
  }
  if (metrics_type != LUA_TNIL && s->spec_.metrics.empty()) {
    lua_pop(L, 2);
    throw ScriptError(path + ": episode_metrics is defined, but no metric is declared (metrics { metric { "
                      "name = ... }, ... })");
  }
  if (metrics_type == LUA_TFUNCTION) {
    keep(s->metrics_, "episode_metrics");
  } else {
    lua_pop(L, 1);
  }
  // oracle and highlight: functions, or nothing.
  for (auto [ref, name] : {std::pair{&s->oracle_, "oracle"}, std::pair{&s->highlight_, "highlight"}}) {
    lua_pushstring(L, name);
    const int type = lua_rawget(L, -2);
    if (type == LUA_TFUNCTION) {
      keep(*ref, name);
    } else if (type != LUA_TNIL) {
      const std::string got = luaL_typename(L, -1);
      lua_pop(L, 2);
      throw ScriptError(path + ": '" + name + "' is a " + got + ", expected a function " + name +
                        "(obs, event) or nothing");
    } else {
      lua_pop(L, 1);
    }
  }
  if (s->oracle_) s->scripted_ = std::make_unique<ScriptedOracle>(*s);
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
  std::string hashed = s->sandbox_->sources();
  for (const std::string& o : overrides) hashed += "\n--set " + o;  // none: the script's hash as before
  s->spec_.hash = fnv1a_hex(hashed);
  return s;
}

// Each agent's observed dimensions: state dimensions, in the state's order, each once.
void Scenario::check_observes() const {
  std::string declared;
  for (const StateDim& d : spec_.state) declared += (declared.empty() ? "" : ", ") + d.name;
  for (const ActionDim& a : spec_.actions) {
    const int line = agent_line(a.name);
    std::size_t next = 0;
    for (const std::string& name : a.observes) {
      std::size_t i = 0;
      while (i < spec_.state.size() && spec_.state[i].name != name) ++i;
      if (i == spec_.state.size() || i < next) {
        throw ScriptError(spec_.file + ":" + std::to_string(line) + ": agent '" + a.name + "' observes '" +
                          name + (i == spec_.state.size() ? "', which is not a state dimension"
                                                          : "' out of the state's order or twice") +
                          " (the state: " + declared + ")");
      }
      next = i + 1;
    }
  }
}

int Scenario::agent_line(const std::string& name) const {
  for (const auto& item : decl_->items) {
    if (item.kind == "agent" && item.action.name == name) return item.line;
  }
  return 0;
}

void Scenario::bind(const Environment& env) {
  const auto& outputs = env.outputs();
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
      throw ScriptError(spec_.file + ":" + std::to_string(agent_line(a.name)) + ": agent '" + a.name +
                        "': unit '" + a.unit + "' is not one of " + units);
    }
    ordered.push_back(std::move(a));
  }
  if (ordered.size() != spec_.actions.size()) {
    for (const auto& a : spec_.actions) {
      bool used = false;
      for (const auto& o : outputs) used = used || o.name == a.name;
      if (!used) {
        throw ScriptError(spec_.file + ":" + std::to_string(agent_line(a.name)) + ": agent '" +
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
  walk_bounds_.assign(spec_.actions.size(), 0);
  max_change_.assign(spec_.actions.size(), 0);
  walked_.assign(spec_.actions.size(), 0);
  requested_.assign(spec_.actions.size(), 0);
  for (std::size_t k = 0; k < spec_.actions.size(); ++k) {
    for (const auto& [agent, bound] : spec_.noise.walk) {
      if (spec_.actions[k].name == agent) walk_bounds_[k] = bound;
    }
    for (const auto& [agent, limit] : spec_.actuation.max_change) {
      if (spec_.actions[k].name == agent) max_change_[k] = limit * spec_.actions[k].to_si;
    }
  }
  // The metrics: none of the environment's names again; score, headline and success name one
  // of the environment's or the scenario's own.
  const auto env_names = metrics_of(env).metric_names();
  std::set<std::string> all(env_names.begin(), env_names.end());
  const std::string at = spec_.file + ":" + std::to_string(decl_->declared.count("metrics") ? decl_->declared["metrics"] : 0) +
                         ": metrics: ";
  for (const MetricSpec& m : spec_.metrics) {
    if (!all.insert(m.name).second) {
      throw ScriptError(at + "'" + m.name + "' is a metric of environment '" + spec_.environment +
                        "' already: name yours otherwise");
    }
  }
  auto known = [&](const std::string& name, const char* key) {
    if (all.count(name)) return;
    std::string list;
    for (const auto& n : all) list += (list.empty() ? "" : ", ") + n;
    throw ScriptError(at + key + " names '" + name + "', which is not a metric (" +
                      (list.empty() ? std::string("there are none") : list) + ")");
  };
  for (const auto& n : spec_.score_metrics) known(n, "score");
  for (const auto& n : spec_.headline_metrics) known(n, "headline");
  if (!spec_.success_metric.empty()) known(spec_.success_metric, "success");
}

std::string Scenario::where(int ref, const char* name) const {
  const auto at = where_.find(ref);
  return at == where_.end() ? name : at->second;
}

std::vector<std::string> Scenario::metric_names() const {
  std::vector<std::string> names;
  for (const MetricSpec& m : spec_.metrics) names.push_back(m.name);
  return names;
}

namespace {

// Whether the table on top of the stack holds exactly `n` entries (counted rawly, to n + 1 at
// most); if not, `count` says how many for a message ("1", "more than 2"). The stack stays.
bool holds_entries(lua_State* L, std::size_t n, std::string& count) {
  const int table = lua_gettop(L);
  std::size_t entries = 0;
  lua_pushnil(L);
  while (lua_next(L, table) != 0 && ++entries <= n) lua_pop(L, 1);
  lua_settop(L, table);
  if (entries == n) return true;
  count = entries > n ? "more than " + std::to_string(n) : std::to_string(entries);
  return false;
}

// A number as a message shows it: NaN and infinities by name, whatever their sign bit.
std::string shown_number(double v) {
  if (std::isnan(v)) return "NaN";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  char text[32];
  std::snprintf(text, sizeof text, "%.17g", v);
  return text;
}

}  // namespace

// episode_metrics(obs, event): exactly the declared names (read rawly), numbers or, for rates,
// booleans or 0 or 1.
void Scenario::metrics(std::span<double> out) const {
  if (spec_.metrics.empty()) return;
  auto& self = const_cast<Scenario&>(*this);  // the Lua state is the scenario's mutable part
  lua_State* L = sandbox_->state();
  Sandbox::HostScope host(*sandbox_);
  const int top = lua_gettop(L);
  self.call_on_step(metrics_, "episode_metrics");
  const std::string here = where(metrics_, "episode_metrics");
  auto names = [&] {
    std::string s;
    for (const MetricSpec& m : spec_.metrics) s += (s.empty() ? "" : ", ") + m.name;
    return s;
  };
  if (lua_type(L, -1) != LUA_TTABLE) {
    const std::string got = luaL_typename(L, -1);
    lua_settop(L, top);
    throw ScriptError(here + " returned a " + got + ", expected a table of the metrics (" + names() + ")");
  }
  if (std::string count; !holds_entries(L, spec_.metrics.size(), count)) {
    lua_settop(L, top);
    throw ScriptError(here + " returned a table of " + count + " entries, expected one per metric (" +
                      names() + ")");
  }
  for (std::size_t i = 0; i < spec_.metrics.size(); ++i) {
    const MetricSpec& m = spec_.metrics[i];
    lua_pushlstring(L, m.name.data(), m.name.size());
    const int type = lua_rawget(L, -2);
    const bool rate = m.summary == MetricSpec::Summary::kRate;
    double v = 0;
    std::string problem;
    if (type == LUA_TBOOLEAN && rate) {
      v = lua_toboolean(L, -1) ? 1.0 : 0.0;
    } else if (type == LUA_TNUMBER) {
      v = lua_tonumber(L, -1);
      if (!std::isfinite(v) || std::abs(v) > 1e9) {
        problem = shown_number(v) + ", expected a finite number of magnitude at most 1e9";
      } else if (rate && v != 0.0 && v != 1.0) {
        problem = shown_number(v) + ", expected a boolean (or 0 or 1) for a rate";
      }
    } else {
      problem = std::string("a ") + (type == LUA_TNIL ? "nothing" : luaL_typename(L, -1)) + ", expected " +
                (rate ? "a boolean" : "a number");
    }
    lua_pop(L, 1);
    if (!problem.empty()) {
      lua_settop(L, top);
      throw ScriptError(here + " returned for metric '" + m.name + "' " + problem);
    }
    out[i] = v;
  }
  lua_settop(L, top);
}

void Scenario::call_on_step(int ref, const char* name) {
  lua_State* L = sandbox_->state();
  lua_rawgeti(L, LUA_REGISTRYINDEX, obs_);
  lua_rawgeti(L, LUA_REGISTRYINDEX, event_);
  call_function(ref, name, 2);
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
    } catch (const ScriptError&) {
      throw;
    } catch (const Error& e) {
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
  // The episode's noise, from the start's generator (drawn from only where noise is declared,
  // so the starts of a scenario without noise are as they were).
  if (!spec_.noise.walk.empty() || spec_.noise.perception > 0) noise_rng_ = Rng(rng.bits());
  std::fill(walked_.begin(), walked_.end(), 0.0);  // from rest
  std::fill(requested_.begin(), requested_.end(), 0.0);
}

// Episode.m's order: the change limited from the speed last walked, then the noise on it.
void Scenario::actuate(std::span<double> command) {
  const std::size_t n = std::min(command.size(), walked_.size());
  std::copy_n(command.begin(), n, requested_.begin());
  for (std::size_t k = 0; k < n; ++k) {
    if (max_change_[k] > 0) command[k] = walked_[k] + std::clamp(command[k] - walked_[k], -max_change_[k], max_change_[k]);
  }
  if (!spec_.noise.walk.empty()) {
    const double factor = 1 + spec_.noise.walk_sd * noise_rng_.normal();  // one draw for every agent
    for (std::size_t k = 0; k < n; ++k) {
      if (walk_bounds_[k] > 0) command[k] *= std::clamp(factor, 1 - walk_bounds_[k], 1 + walk_bounds_[k]);
    }
  }
  std::copy_n(command.begin(), n, walked_.begin());
}

void Scenario::observe(const Environment& env) {
  lua_State* L = sandbox_->state();
  Sandbox::HostScope host(*sandbox_);
  lua_rawgeti(L, LUA_REGISTRYINDEX, obs_);
  {
    TableWriter w(L, -1);
    env.observe(w);
    // What the agents asked for, before the actuation limits and the walk noise (SI).
    RecordWriter& r = w.child("requested");
    const auto& outputs = env.outputs();
    for (std::size_t k = 0; k < outputs.size() && k < requested_.size(); ++k) {
      r.number(outputs[k].name.c_str(), requested_[k]);
    }
    r.done();
  }
  lua_rawgeti(L, LUA_REGISTRYINDEX, event_);
  {
    TableWriter w(L, -1);
    env.events(w);
  }
  lua_pop(L, 2);
}

void Scenario::state(std::span<double> state) {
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
  if (spec_.noise.perception > 0) {  // one draw for every continuous feature
    const double factor = 1 + noise_rng_.uniform(-spec_.noise.perception, spec_.noise.perception);
    for (std::size_t i = 0; i < n; ++i) {
      if (spec_.state[i].kind == StateDim::Kind::kContinuous) state[i] *= factor;
    }
  }
}

double Scenario::reward(std::span<double> per_agent) {
  const std::size_t agents = spec_.centralized ? 1 : spec_.actions.size();
  if (per_agent.size() != 1 && per_agent.size() != agents) {
    throw UsageError("Scenario::reward: room for " + std::to_string(per_agent.size()) +
                     " rewards; the scenario has " + std::to_string(agents) + " agents");
  }
  lua_State* L = sandbox_->state();
  Sandbox::HostScope host(*sandbox_);
  const int top = lua_gettop(L);
  call_on_step(reward_, "reward");
  const std::string here = where(reward_, "reward");
  auto checked = [&](const std::string& what) {
    const double r = lua_tonumber(L, -1);
    if (lua_type(L, -1) != LUA_TNUMBER) {
      const std::string got = luaL_typename(L, -1);
      lua_settop(L, top);
      throw ScriptError(here + " returned " + what + "a " + got + ", expected a number");
    }
    if (!std::isfinite(r) || std::abs(r) > 1e9) {
      lua_settop(L, top);
      throw ScriptError(here + " returned " + what + std::to_string(r) +
                        ", expected a finite number of magnitude at most 1e9");
    }
    return r;
  };
  if (lua_type(L, -1) != LUA_TTABLE) {  // one reward for all agents
    const double r = checked("");
    lua_settop(L, top);
    std::fill(per_agent.begin(), per_agent.end(), r);
    return r;
  }
  // One reward per agent, keyed by the agents' names: exactly those keys (read rawly).
  if (spec_.centralized) {
    lua_settop(L, top);
    throw ScriptError(here + " returned a table, but a centralized scenario has one agent: "
                      "return a number");
  }
  if (std::string count; !holds_entries(L, agents, count)) {
    lua_settop(L, top);
    throw ScriptError(here + " returned a table of " + count +
                      " entries, expected one number per agent (" + agent_names() + ")");
  }
  double sum = 0;
  for (std::size_t k = 0; k < agents; ++k) {
    const std::string& name = spec_.actions[k].name;
    lua_pushlstring(L, name.data(), name.size());
    if (lua_rawget(L, -2) == LUA_TNIL) {
      lua_settop(L, top);
      throw ScriptError(here + " returned a table without agent '" + name +
                        "', expected one number per agent (" + agent_names() + ")");
    }
    const double r = checked("for agent '" + name + "' ");
    lua_pop(L, 1);
    if (per_agent.size() == agents) per_agent[k] = r;
    sum += r;
  }
  lua_settop(L, top);
  const double mean = sum / static_cast<double>(agents);
  if (per_agent.size() != agents) per_agent[0] = mean;
  return mean;
}

std::string Scenario::agent_names() const {
  std::string names;
  for (const auto& a : spec_.actions) names += (names.empty() ? "" : ", ") + a.name;
  return names;
}

bool Scenario::terminal() {
  lua_State* L = sandbox_->state();
  Sandbox::HostScope host(*sandbox_);
  const int top = lua_gettop(L);
  call_on_step(terminal_, "terminal");
  const bool boolean = lua_isboolean(L, -1);
  const bool v = lua_toboolean(L, -1);
  const std::string got = luaL_typename(L, -1);
  lua_settop(L, top);
  if (!boolean) {
    throw ScriptError(where(terminal_, "terminal") + " returned a " + got + ", expected a boolean");
  }
  return v;
}

void Scenario::oracle_command(std::span<double> command) {
  const std::size_t agents = spec_.actions.size();
  if (!oracle_ || command.size() != agents) {
    throw UsageError("Scenario::oracle_command: " + std::string(oracle_ ? "room for " + std::to_string(command.size()) +
                     " commands; the scenario has " + std::to_string(agents) + " agents" : "the scenario defines no oracle"));
  }
  lua_State* L = sandbox_->state();
  Sandbox::HostScope host(*sandbox_);
  const int top = lua_gettop(L);
  call_on_step(oracle_, "oracle");
  const std::string here = where(oracle_, "oracle");
  auto fail = [&](const std::string& what) {
    lua_settop(L, top);
    throw ScriptError(here + " returned " + what);
  };
  if (lua_type(L, -1) != LUA_TTABLE) {
    fail(std::string("a ") + luaL_typename(L, -1) + ", expected one number per agent (" + agent_names() + ")");
  }
  if (std::string count; !holds_entries(L, agents, count)) {
    fail("a table of " + count + " entries, expected one number per agent (" + agent_names() + ")");
  }
  for (std::size_t k = 0; k < agents; ++k) {
    const ActionDim& a = spec_.actions[k];
    lua_pushlstring(L, a.name.data(), a.name.size());
    const int type = lua_rawget(L, -2);
    const double v = lua_tonumber(L, -1);
    lua_pop(L, 1);
    if (type != LUA_TNUMBER) {
      fail(std::string(type == LUA_TNIL ? "no number" : std::string("a ") + lua_typename(L, type)) + " for agent '" +
           a.name + "', expected a number in " + a.unit);
    }
    if (!std::isfinite(v)) fail(shown_number(v) + " for agent '" + a.name + "', expected a finite number");
    const auto [lo, hi] = std::minmax_element(a.values.begin(), a.values.end());
    command[k] = std::clamp(v, *lo, *hi) * a.to_si;
  }
  lua_settop(L, top);
}

std::string Scenario::highlight() {
  if (!highlight_) return {};
  lua_State* L = sandbox_->state();
  Sandbox::HostScope host(*sandbox_);
  const int top = lua_gettop(L);
  call_on_step(highlight_, "highlight");
  const int type = lua_type(L, -1);
  std::string label;
  if (type == LUA_TSTRING) {
    std::size_t n = 0;
    const char* text = lua_tolstring(L, -1, &n);
    label.assign(text, n);
  }
  const bool returned_true = type == LUA_TBOOLEAN && lua_toboolean(L, -1);
  lua_settop(L, top);
  const std::string here = where(highlight_, "highlight");
  if (type == LUA_TNIL || (type == LUA_TBOOLEAN && !returned_true)) return {};
  if (type != LUA_TSTRING) {
    throw ScriptError(here + " returned " + (type == LUA_TBOOLEAN ? std::string("true") : std::string("a ") + lua_typename(L, type)) +
                      ", expected a name (a string), false or nil");
  }
  if (label.empty() || label.size() > 40 || !fsrl::text_problem(label).empty()) {
    throw ScriptError(here + " returned '" + fsrl::escape_text(label, 40) +
                      "', expected a name of 1 to 40 bytes of clean text");
  }
  return label;
}

}  // namespace fsrl::trainer
