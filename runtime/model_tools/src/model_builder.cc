#include "fsrl/model_tools/model_builder.h"

#include <cmath>
#include <random>

#include "fsrl/policy.h"

namespace fsrl {
namespace {

// Uniform in [0, 1) from the top 53 bits: the same on every platform, unlike the standard
// distributions whose algorithms are implementation-defined.
double unit_uniform(std::mt19937_64& rng) {
  return static_cast<double>(rng() >> 11) * 0x1.0p-53;
}

StateDim continuous(std::string name, std::string unit, double lo, double hi, int cores) {
  return {std::move(name), std::move(unit), StateDim::Kind::kContinuous, lo, hi, cores};
}

Agent agent(std::string name, std::vector<std::string> outputs, std::vector<std::string> units,
            std::vector<double> values, std::size_t features) {
  Agent a{std::move(name), std::move(outputs), std::move(units), std::move(values), {}, {}};
  a.weights.assign(features * a.num_actions(), 0.0f);
  return a;
}

}  // namespace

std::vector<double> linspace(double lo, double hi, int count) {
  std::vector<double> v;
  for (int i = 0; i < count; ++i) {
    v.push_back(count == 1 ? lo : lo + (hi - lo) * i / (count - 1));
  }
  return v;
}

Model make_paper_model(Decomposition decomposition, const std::string& kernel) {
  Model m;
  m.state = {continuous("rho", "mm", 0.0, 800.0, 15), continuous("gamma", "deg", -70.0, 70.0, 11),
             continuous("phi", "deg", -90.0, 90.0, 13),
             StateDim{"phaseType", "", StateDim::Kind::kDiscrete, 0.0, 1.0, 2}};
  m.basis = BasisSpec{kernel, 0.5, 3.0, true};
  const auto vx = linspace(0.0, 120.0, 16);
  const auto vy = linspace(-70.0, 70.0, 15);
  const auto vt = linspace(-30.0, 30.0, 17);
  const std::size_t features = m.num_features();
  if (decomposition == Decomposition::kDecentralized) {
    m.agents.push_back(agent("vx", {"vx"}, {"mm/s"}, vx, features));
    m.agents.push_back(agent("vy", {"vy"}, {"mm/s"}, vy, features));
    m.agents.push_back(agent("vtheta", {"vtheta"}, {"deg/s"}, vt, features));
  } else {
    std::vector<double> joint;
    for (double x : vx) {
      for (double y : vy) {
        for (double t : vt) joint.insert(joint.end(), {x, y, t});
      }
    }
    m.agents.push_back(agent("joint", {"vx", "vy", "vtheta"}, {"mm/s", "mm/s", "deg/s"},
                             std::move(joint), features));
  }
  m.provenance["kernel"] = kernel;
  return m;
}

void randomise_weights(Model& model, std::uint64_t seed, float scale) {
  std::mt19937_64 rng(seed);
  for (Agent& a : model.agents) {
    for (float& w : a.weights) {
      w = static_cast<float>((2.0 * unit_uniform(rng) - 1.0) * scale);
    }
  }
}

std::vector<double> random_states(const Model& model, std::size_t count, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::vector<double> states;
  for (std::size_t r = 0; r < count; ++r) {
    for (const StateDim& d : model.state) {
      const double u = unit_uniform(rng);
      states.push_back(d.kind == StateDim::Kind::kContinuous
                           ? d.min + u * (d.max - d.min)
                           : std::floor(u * static_cast<double>(d.count)));
    }
  }
  return states;
}

void add_golden_examples(Model& model, std::shared_ptr<const BasisPlugin> plugin,
                         std::size_t count, std::uint64_t seed) {
  model.golden = {};
  const auto states = random_states(model, count, seed);
  Policy::Options options;
  options.verify_golden = false;
  const auto policy = Policy::create(model, std::move(plugin), options);
  model.golden = compute_golden_examples(*policy, states);
}

}  // namespace fsrl
