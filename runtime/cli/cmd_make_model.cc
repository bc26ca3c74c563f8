// fsrl-runtime make-model: a model with zero or random weights for a layout, for tests,
// benchmarks and demos.
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>

#include "commands.h"
#include "fsrl/error.h"
#include "fsrl/model_tools/model_builder.h"
#include "fsrl/model_file.h"

namespace fsrl::cli {
namespace {

using nlohmann::json;

// Strict JSON access: every key must be known, required ones present, numbers numeric.
void expect_keys(const json& j, const std::string& where, const std::set<std::string>& required,
                 const std::set<std::string>& optional) {
  if (!j.is_object()) throw Error(where + ": expected an object");
  for (const auto& [k, v] : j.items()) {
    if (!required.count(k) && !optional.count(k)) throw Error(where + ": unknown key '" + k + "'");
  }
  for (const auto& k : required) {
    if (!j.contains(k)) throw Error(where + ": missing key '" + k + "'");
  }
}

double number(const json& j, const std::string& key, const std::string& where) {
  if (!j.at(key).is_number()) throw Error(where + "." + key + ": expected a number");
  return j.at(key).get<double>();
}

int integer(const json& j, const std::string& key, const std::string& where) {
  if (!j.at(key).is_number_integer()) throw Error(where + "." + key + ": expected an integer");
  return j.at(key).get<int>();
}

std::string text(const json& j, const std::string& key, const std::string& where) {
  if (!j.at(key).is_string()) throw Error(where + "." + key + ": expected a string");
  return j.at(key).get<std::string>();
}

// A layout file: {"state": [...], "agents": [...], "centralized": false, "basis": {...}}.
// See `fsrl-runtime make-model --help`.
Model model_from_layout_file(const std::string& path, const std::string& kernel) {
  std::ifstream in(path);
  if (!in) throw Error(path + ": cannot open layout file");
  json j;
  try {
    j = json::parse(in);
  } catch (const json::parse_error& e) {
    throw Error(path + ": not JSON: " + e.what());
  }
  expect_keys(j, path, {"state", "agents"}, {"centralized", "basis"});
  Model m;
  m.basis.kernel = kernel;
  if (j.contains("basis")) {
    const json& b = j["basis"];
    expect_keys(b, path + ": basis", {}, {"sigma", "width", "normalised"});
    if (b.contains("sigma")) m.basis.sigma = number(b, "sigma", "basis");
    if (b.contains("width")) m.basis.width = number(b, "width", "basis");
    if (b.contains("normalised")) {
      if (!b["normalised"].is_boolean()) throw Error(path + ": basis.normalised: expected true or false");
      m.basis.normalised = b["normalised"].get<bool>();
    }
  }
  if (!j["state"].is_array() || !j["agents"].is_array()) {
    throw Error(path + ": 'state' and 'agents' must be arrays");
  }
  for (std::size_t i = 0; i < j["state"].size(); ++i) {
    const json& d = j["state"][i];
    const std::string where = path + ": state[" + std::to_string(i) + "]";
    if (d.is_object() && d.contains("values")) {
      expect_keys(d, where, {"name", "values"}, {});
      const int n = integer(d, "values", where);
      m.state.push_back({text(d, "name", where), "", StateDim::Kind::kDiscrete, 0.0,
                         static_cast<double>(n - 1), n});
    } else {
      expect_keys(d, where, {"name", "min", "max", "cores"}, {"unit"});
      m.state.push_back({text(d, "name", where), d.contains("unit") ? text(d, "unit", where) : "",
                         StateDim::Kind::kContinuous, number(d, "min", where),
                         number(d, "max", where), integer(d, "cores", where)});
    }
  }
  validate_state_space(m.state);
  std::vector<Agent> dims;
  for (std::size_t k = 0; k < j["agents"].size(); ++k) {
    const json& a = j["agents"][k];
    const std::string where = path + ": agents[" + std::to_string(k) + "]";
    expect_keys(a, where, {"name", "min", "max", "actions"}, {"unit", "observes"});
    const std::string unit = a.contains("unit") ? text(a, "unit", where) : "";
    dims.push_back(Agent{text(a, "name", where), {text(a, "name", where)}, {unit},
                         linspace(number(a, "min", where), number(a, "max", where),
                                  integer(a, "actions", where)),
                         {}, {}});
    if (a.contains("observes")) {  // names of state dimensions, in the state's order
      if (!a["observes"].is_array()) throw Error(where + ".observes: expected an array of names");
      for (const json& name : a["observes"]) {
        std::size_t i = 0;
        while (i < m.state.size() && !(name.is_string() && name.get<std::string>() == m.state[i].name)) ++i;
        if (i == m.state.size()) throw Error(where + ".observes: " + name.dump() + " is not a state dimension");
        dims.back().observes.push_back(i);
      }
      if (dims.back().observes.size() == m.state.size()) dims.back().observes.clear();  // all of them
    }
  }
  if (j.contains("centralized") && !j["centralized"].is_boolean()) {
    throw Error(path + ": centralized: expected true or false");
  }
  const bool centralized = j.value("centralized", false);
  if (centralized) {
    for (const Agent& d : dims) {
      if (!d.observes.empty()) throw Error(path + ": agents: 'observes' is for decentralized agents");
    }
    Agent joint{"joint", {}, {}, {}, {}, {}};
    std::size_t combos = 1;
    for (const Agent& d : dims) {
      joint.outputs.push_back(d.name);
      joint.output_units.push_back(d.output_units[0]);
      combos *= d.action_values.size();
      if (combos > (std::size_t{1} << 20)) throw Error(path + ": too many joint actions");
    }
    // Joint actions in row-major order over the agents, the last varying fastest.
    for (std::size_t c = 0; c < combos; ++c) {
      std::vector<double> row(dims.size());
      std::size_t rest = c;
      for (std::size_t k = dims.size(); k-- > 0;) {
        row[k] = dims[k].action_values[rest % dims[k].action_values.size()];
        rest /= dims[k].action_values.size();
      }
      joint.action_values.insert(joint.action_values.end(), row.begin(), row.end());
    }
    dims = {joint};
  }
  m.agents = std::move(dims);
  for (std::size_t k = 0; k < m.agents.size(); ++k) {
    Agent& a = m.agents[k];
    const std::size_t features = m.num_features(k);
    if (a.num_actions() > kMaxWeights / features) throw Error(path + ": too many weights");
    a.weights.assign(features * a.num_actions(), 0.0f);
  }
  m.provenance["kernel"] = kernel;
  m.provenance["layout"] = path;
  return m;
}

}  // namespace

void add_make_model(CLI::App& app, int& exit_code) {
  auto* cmd = app.add_subcommand(
      "make-model", "Write a model with zero or random weights (the paper's layout by default).");
  struct Args {
    std::string out, layout = "paper", kernel = "gaussian3sigma", weights = "random";
    std::uint64_t seed = 1;
    float scale = 1.0f;
    std::size_t golden = 16;
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("-o,--output", a->out, "model file to write (atomically)")->required();
  cmd->add_option("--layout", a->layout,
                  "paper: D-RL, 3 agents (Table 1); paper-crl: C-RL, one agent over 4080 joint "
                  "actions; or a JSON file: {\"state\": [{\"name\", \"unit\", \"min\", "
                  "\"max\", \"cores\"} or {\"name\", \"values\"}], \"agents\": [{\"name\", "
                  "\"unit\", \"min\", \"max\", \"actions\", \"observes\": [state names]}], \"centralized\": false, "
                  "\"basis\": {\"sigma\", \"width\", \"normalised\"}}")
      ->capture_default_str();
  cmd->add_option("--kernel", a->kernel, "basis kernel (a plugin name)")->capture_default_str();
  cmd->add_option("--weights", a->weights, "random (uniform in [-scale, scale)) or zero")
      ->check(CLI::IsMember({"random", "zero"}))
      ->capture_default_str();
  cmd->add_option("--seed", a->seed, "seed of the weights and golden states")->capture_default_str();
  cmd->add_option("--scale", a->scale, "half-range of random weights")->capture_default_str();
  cmd->add_option("--golden", a->golden, "number of golden examples")
      ->check(CLI::Range(std::size_t{1}, kMaxGolden))
      ->capture_default_str();
  cmd->callback([a, &exit_code] {
    try {
      Model m = a->layout == "paper"       ? make_paper_model(Decomposition::kDecentralized, a->kernel)
                : a->layout == "paper-crl" ? make_paper_model(Decomposition::kCentralized, a->kernel)
                                           : model_from_layout_file(a->layout, a->kernel);
      if (a->weights == "random") randomise_weights(m, a->seed, a->scale);
      auto plugin = BasisPlugin::find(a->kernel);
      m.provenance["generator"] = std::string("fsrl-runtime make-model");
      m.provenance["seed"] = static_cast<std::int64_t>(a->seed);
      m.provenance["weights"] = a->weights;
      m.provenance["kernel_version"] = plugin->version();
      add_golden_examples(m, plugin, a->golden, a->seed + 1);
      write_model_file(a->out, m);
      std::printf("wrote %s (%s, kernel %s, %s weights, seed %llu)\n", a->out.c_str(),
                  a->layout.c_str(), a->kernel.c_str(), a->weights.c_str(),
                  static_cast<unsigned long long>(a->seed));
      exit_code = kExitOk;
    } catch (const Error& e) {
      print_error("error", e.what());
      exit_code = kExitInvalid;
    }
  });
}

}  // namespace fsrl::cli
