// What a model file holds, as JSON: `fsrl-runtime inspect --json` and Python's Policy.inspect().
#include "fsrl/model_tools/model_json.h"

#include <algorithm>

#include "fsrl/model_file.h"

namespace fsrl {

nlohmann::json model_json(const Model& m) {
  using nlohmann::json;
  json j;
  j["schema"] = kModelSchemaName;
  j["schema_version"] = m.schema_version();
  for (const StateDim& d : m.state) {
    json s{{"name", d.name}, {"unit", d.unit}, {"count", d.count}};
    s["kind"] = d.kind == StateDim::Kind::kContinuous ? "continuous" : "discrete";
    if (d.kind == StateDim::Kind::kContinuous) {
      s["min"] = d.min;
      s["max"] = d.max;
    }
    j["state"].push_back(s);
  }
  j["basis"] = {{"kernel", m.basis.kernel},
                {"sigma", m.basis.sigma},
                {"width", m.basis.width},
                {"normalised", m.basis.normalised}};
  std::size_t bytes = 0;
  for (std::size_t k = 0; k < m.agents.size(); ++k) {
    const Agent& a = m.agents[k];
    json aj{{"name", a.name}, {"outputs", a.outputs}, {"output_units", a.output_units},
            {"actions", a.num_actions()}, {"features", m.num_features(k)}};
    for (std::size_t i : m.observed(k)) aj["observes"].push_back(m.state[i].name);
    for (std::size_t p = 0; p < a.num_outputs(); ++p) {
      double lo = a.action_values[p], hi = lo;
      for (std::size_t r = 0; r < a.num_actions(); ++r) {
        lo = std::min(lo, a.action_values[r * a.num_outputs() + p]);
        hi = std::max(hi, a.action_values[r * a.num_outputs() + p]);
      }
      aj["ranges"].push_back({lo, hi});
    }
    bytes += a.weights.size() * sizeof(float);
    j["agents"].push_back(aj);
  }
  j["features"] = m.num_features();
  j["weights_bytes"] = bytes;
  for (const auto& [k, v] : m.provenance) {
    std::visit([&, key = k](const auto& x) { j["provenance"][key] = x; }, v);
  }
  j["golden_examples"] = m.golden.count(m.state.size());
  return j;
}

}  // namespace fsrl
