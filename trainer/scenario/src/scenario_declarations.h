#pragma once
// The declaration functions of a scenario script (scenario, basis, learning, noise, state, agents,
// continuous, discrete, agent, metrics, metric; docs/scenario-api.md): each reads its table argument strictly
// and records what it declares, checking budgets before anything is allocated from them.
// Internal to fsrl_scenario. Thread safety: as the Sandbox they run in.

#include <lua.hpp>

#include <map>
#include <set>
#include <string>
#include <vector>

#include "fsrl/scenario/scenario.h"

namespace fsrl::trainer {

/// The marker key a continuous/discrete/agent declaration leaves in the table it returns.
inline constexpr const char* kMarker = "fsrl_declaration";

struct Scenario::Declarations {
  struct Item {
    std::string kind;  // "continuous", "discrete", "agent", "metric"
    int line = 0;
    StateDim dim;
    ActionDim action;
    MetricSpec metric;
  };
  ScenarioSpec* spec = nullptr;
  std::vector<Item> items;
  // Command-line overrides per section: (key, value text), applied to the section's table.
  std::map<std::string, std::vector<std::pair<std::string, std::string>>> overrides;
  std::set<std::string> overridden;  // the sections whose declaration took their overrides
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
                               " continuous, discrete, agent and metric declarations");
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

/// Installs the declaration functions into the environment table at stack index `env`; they
/// collect into `decl` (which must outlive the script's run).
void install_declarations(lua_State* L, int env, Scenario::Declarations* decl);

}  // namespace fsrl::trainer
