#include "fsrl/model.h"

#include <cmath>
#include <cstdint>
#include <set>

#include "fsrl/error.h"
#include "fsrl/text.h"
#include "format.h"

namespace fsrl {
namespace {

void check_identifier(const std::string& field, const std::string& s) {
  if (!is_model_name(s)) {
    throw Error(field + ": '" + escape_text(s, 64) + "' is not a name (1 to 256 of [A-Za-z0-9_.-])");
  }
}

// Clean text (fsrl/text.h: valid UTF-8, no control characters) of at most `max_len` bytes.
void check_text(const std::string& field, const std::string& s, std::size_t max_len) {
  if (s.size() > max_len) {
    throw Error(field + ": string of " + std::to_string(s.size()) + " bytes exceeds " +
                std::to_string(max_len));
  }
  if (const std::string problem = text_problem(s); !problem.empty()) {
    throw Error(field + ": not clean text: " + problem + " ('" + escape_text(s, 64) + "')");
  }
}

template <typename T>
void check_finite(const std::string& field, const std::vector<T>& values) {
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (!std::isfinite(values[i])) {
      throw Error(field + "[" + std::to_string(i) + "]: value " + format_number(values[i]) +
                  " is not finite");
    }
    if (std::abs(values[i]) > kMaxMagnitude) {
      throw Error(field + "[" + std::to_string(i) + "]: value " + format_number(values[i]) +
                  " exceeds the limit of " + format_number(kMaxMagnitude) + " in magnitude");
    }
  }
}

// Types that provenance keys known to fsrl must have; other keys are free.
const std::map<std::string, std::size_t>& known_provenance_types() {
  static const std::map<std::string, std::size_t> types = {
      {"scenario", 0},     {"scenario_sha256", 0}, {"kernel", 0},      {"fsrl_version", 0},
      {"created_utc", 0},  {"generator", 0},       {"hdf5_version", 0}, {"seed", 1},
      {"episodes", 1},     {"trials", 1}};
  return types;
}

}  // namespace

bool is_model_name(const std::string& s) {
  if (s.empty() || s.size() > kMaxStringLength) return false;
  for (char c : s) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                    c == '_' || c == '.' || c == '-';
    if (!ok) return false;
  }
  return true;
}

void validate_state_space(const std::vector<StateDim>& state) {
  if (state.empty() || state.size() > kMaxStateDims) {
    throw Error("/state: " + std::to_string(state.size()) + " dimensions, expected 1 to " +
                std::to_string(kMaxStateDims));
  }
  std::set<std::string> names;
  for (std::size_t i = 0; i < state.size(); ++i) {
    const StateDim& d = state[i];
    const std::string at = "[" + std::to_string(i) + "]";
    check_identifier("/state/name" + at, d.name);
    if (!names.insert(d.name).second) throw Error("/state/name" + at + ": duplicate '" + d.name + "'");
    check_text("/state/unit" + at, d.unit, kMaxStringLength);
    if (!std::isfinite(d.min)) throw Error("/state/min" + at + ": value " + format_number(d.min) + " is not finite");
    if (!std::isfinite(d.max)) throw Error("/state/max" + at + ": value " + format_number(d.max) + " is not finite");
    if (d.kind == StateDim::Kind::kContinuous) {
      if (d.count < 2) {
        throw Error("/state/count" + at + ": continuous dimension '" + d.name + "' has " +
                    std::to_string(d.count) + " cores, expected at least 2");
      }
      if (!(d.max > d.min)) {
        throw Error("/state/max" + at + ": " + format_number(d.max) + " is not above min " +
                    format_number(d.min));
      }
      // Derived values must be finite too: min -1e308, max 1e308 has max - min = inf.
      const double spacing = d.spacing();
      if (!std::isfinite(d.max - d.min) || !(spacing > 0) || !std::isfinite(1.0 / spacing)) {
        throw Error("/state/max" + at + ": the range " + format_number(d.min) + " .. " +
                    format_number(d.max) + " over " + std::to_string(d.count) +
                    " cores has no finite, positive spacing");
      }
    } else {
      if (d.count < 1) {
        throw Error("/state/count" + at + ": discrete dimension '" + d.name + "' has " +
                    std::to_string(d.count) + " values, expected at least 1");
      }
      if (d.min != 0.0 || d.max != static_cast<double>(d.count - 1)) {
        throw Error("/state/min" + at + ": discrete dimension '" + d.name +
                    "' must span 0 to count - 1 = " + std::to_string(d.count - 1));
      }
    }
  }
  std::uint64_t features = 1;  // 64 bits: a product of counts must not wrap a 32-bit size_t
  for (const StateDim& d : state) {
    features *= static_cast<std::uint64_t>(d.count);
    if (features > kMaxFeatures) {
      throw Error("/state/count: the product of counts exceeds " + std::to_string(kMaxFeatures) +
                  " features");
    }
  }
}

namespace {

void validate_basis(const BasisSpec& b) {
  check_identifier("/basis.kernel", b.kernel);
  if (!std::isfinite(b.sigma) || b.sigma <= 0.0) {
    throw Error("/basis.sigma: " + format_number(b.sigma) + " is not a positive finite number");
  }
  if (!std::isfinite(b.width) || b.width <= 0.0) {
    throw Error("/basis.width: " + format_number(b.width) + " is not a positive finite number");
  }
}

// Agent::observes: empty, or a proper subset of the dimensions in ascending order.
void validate_observes(const std::string& at, const std::vector<std::size_t>& observes,
                       const std::vector<StateDim>& state) {
  if (observes.empty()) return;
  if (observes.size() >= state.size()) {
    throw Error(at + "/observes: lists " + std::to_string(observes.size()) + " of the " +
                std::to_string(state.size()) +
                " dimensions (an agent that observes them all lists none: version 1)");
  }
  for (std::size_t i = 0; i < observes.size(); ++i) {
    if (observes[i] >= state.size()) {
      throw Error(at + "/observes[" + std::to_string(i) + "]: dimension " +
                  std::to_string(observes[i]) + " does not exist (" + std::to_string(state.size()) +
                  " dimensions)");
    }
    if (i > 0 && observes[i] <= observes[i - 1]) {
      throw Error(at + "/observes[" + std::to_string(i) + "]: '" + state[observes[i]].name +
                  "' is not after '" + state[observes[i - 1]].name +
                  "' (the observed dimensions go in the state's order, each once)");
    }
  }
}

void validate_agents(const Model& m) {
  if (m.agents.empty() || m.agents.size() > kMaxAgents) {
    throw Error("/agents: " + std::to_string(m.agents.size()) + " agents, expected 1 to " +
                std::to_string(kMaxAgents));
  }
  std::size_t total_weights = 0;
  std::set<std::string> names;
  for (std::size_t k = 0; k < m.agents.size(); ++k) {
    const Agent& a = m.agents[k];
    const std::string at = "/agents/" + std::to_string(k);
    check_identifier(at + ".name", a.name);
    if (!names.insert(a.name).second) throw Error(at + ".name: duplicate '" + a.name + "'");
    validate_observes(at, a.observes, m.state);
    const std::size_t features = m.num_features(k);
    if (a.outputs.empty() || a.outputs.size() > kMaxStateDims) {
      throw Error(at + "/outputs: " + std::to_string(a.outputs.size()) +
                  " outputs, expected 1 to " + std::to_string(kMaxStateDims));
    }
    for (std::size_t p = 0; p < a.outputs.size(); ++p) {
      check_identifier(at + "/outputs[" + std::to_string(p) + "]", a.outputs[p]);
    }
    if (a.output_units.size() != a.outputs.size()) {
      throw Error(at + "/output_units: " + std::to_string(a.output_units.size()) +
                  " units for " + std::to_string(a.outputs.size()) + " outputs");
    }
    for (std::size_t p = 0; p < a.output_units.size(); ++p) {
      check_text(at + "/output_units[" + std::to_string(p) + "]", a.output_units[p], kMaxStringLength);
    }
    if (a.action_values.empty() || a.action_values.size() % a.outputs.size() != 0) {
      throw Error(at + "/action_values: " + std::to_string(a.action_values.size()) +
                  " values do not form rows of " + std::to_string(a.outputs.size()));
    }
    check_finite(at + "/action_values", a.action_values);
    const std::size_t actions = a.num_actions();
    if (actions > kMaxWeights / features) {
      throw Error(at + "/weights: " + std::to_string(features) + " x " + std::to_string(actions) +
                  " weights exceed the limit of " + std::to_string(kMaxWeights));
    }
    if (a.weights.size() != features * actions) {
      throw Error(at + "/weights: " + std::to_string(a.weights.size()) + " weights, expected " +
                  std::to_string(features) + " features x " + std::to_string(actions) + " actions");
    }
    total_weights += a.weights.size();
    if (total_weights > kMaxWeights) {
      throw Error(at + "/weights: all agents together exceed " + std::to_string(kMaxWeights) +
                  " weights");
    }
    check_finite(at + "/weights", a.weights);
  }
}

void validate_provenance(const Model& m) {
  for (const auto& [key, value] : m.provenance) {
    check_identifier("/provenance." + key, key);
    const auto known = known_provenance_types().find(key);
    if (known != known_provenance_types().end() && known->second != value.index()) {
      static const char* kTypeNames[] = {"a string", "an integer", "a number"};
      throw Error("/provenance." + key + ": must be " + kTypeNames[known->second]);
    }
    if (const auto* s = std::get_if<std::string>(&value)) {
      check_text("/provenance." + key, *s, 65536);
    }
    if (const auto* d = std::get_if<double>(&value); d && !std::isfinite(*d)) {
      throw Error("/provenance." + key + ": value " + format_number(*d) + " is not finite");
    }
  }
}

void validate_golden(const Model& m) {
  const GoldenExamples& g = m.golden;
  const std::size_t dims = m.state.size();
  if (g.states.size() % dims != 0) {
    throw Error("/golden/states: " + std::to_string(g.states.size()) +
                " values do not form rows of " + std::to_string(dims));
  }
  const std::size_t rows = g.count(dims);
  if (rows > kMaxGolden) {
    throw Error("/golden/states: " + std::to_string(rows) + " examples exceed " +
                std::to_string(kMaxGolden));
  }
  if (g.q_values.size() != rows * m.total_actions()) {
    throw Error("/golden/q_values: " + std::to_string(g.q_values.size()) + " values, expected " +
                std::to_string(rows) + " x " + std::to_string(m.total_actions()));
  }
  if (g.actions.size() != rows * m.agents.size()) {
    throw Error("/golden/actions: " + std::to_string(g.actions.size()) + " values, expected " +
                std::to_string(rows) + " x " + std::to_string(m.agents.size()));
  }
  check_finite("/golden/states", g.states);
  check_finite("/golden/q_values", g.q_values);
  for (std::size_t r = 0; r < rows; ++r) {
    for (std::size_t i = 0; i < dims; ++i) {
      const StateDim& d = m.state[i];
      const double v = g.states[r * dims + i];
      if (d.kind == StateDim::Kind::kDiscrete &&
          (v != std::floor(v) || v < 0.0 || v >= static_cast<double>(d.count))) {
        throw Error("/golden/states[" + std::to_string(r) + "][" + std::to_string(i) + "]: " +
                    format_number(v) + " is not a value of discrete dimension '" + d.name + "'");
      }
    }
    for (std::size_t k = 0; k < m.agents.size(); ++k) {
      const std::int32_t a = g.actions[r * m.agents.size() + k];
      if (a < 0 || static_cast<std::size_t>(a) >= m.agents[k].num_actions()) {
        throw Error("/golden/actions[" + std::to_string(r) + "][" + std::to_string(k) + "]: " +
                    std::to_string(a) + " is not an action of agent '" + m.agents[k].name + "'");
      }
    }
  }
}

}  // namespace

std::size_t Model::num_features() const {
  std::size_t n = 1;
  for (const StateDim& d : state) n *= static_cast<std::size_t>(d.count > 0 ? d.count : 0);
  return n;
}

std::vector<std::size_t> Model::observed(std::size_t agent) const {
  const std::vector<std::size_t>& listed = agents[agent].observes;
  if (!listed.empty()) return listed;
  std::vector<std::size_t> all(state.size());
  for (std::size_t i = 0; i < all.size(); ++i) all[i] = i;
  return all;
}

std::size_t Model::num_features(std::size_t agent) const {
  std::size_t n = 1;
  for (std::size_t i : observed(agent)) {
    n *= static_cast<std::size_t>(i < state.size() && state[i].count > 0 ? state[i].count : 0);
  }
  return n;
}

std::vector<Model::ObservedSet> Model::observed_sets() const {
  std::vector<ObservedSet> sets;
  for (std::size_t k = 0; k < agents.size(); ++k) {
    std::vector<std::size_t> dims = observed(k);
    std::size_t v = 0;
    while (v < sets.size() && sets[v].dims != dims) ++v;
    if (v == sets.size()) sets.push_back({std::move(dims), {}});
    sets[v].agents.push_back(k);
  }
  return sets;
}

std::int32_t Model::schema_version() const {
  for (const Agent& a : agents) {
    if (!a.observes.empty()) return 2;
  }
  return 1;
}

std::size_t Model::total_actions() const {
  std::size_t n = 0;
  for (const Agent& a : agents) n += a.num_actions();
  return n;
}

void Model::validate() const {
  validate_state_space(state);
  validate_basis(basis);
  validate_agents(*this);
  validate_provenance(*this);
  validate_golden(*this);
}

}  // namespace fsrl
