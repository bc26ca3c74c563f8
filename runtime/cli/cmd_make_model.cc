// fsrl-runtime make-model: a model with zero or random weights for a layout, for tests,
// benchmarks and demos.
#include <cstdio>

#include "commands.h"
#include "fsrl/error.h"
#include "fsrl/model_builder.h"
#include "fsrl/model_file.h"

namespace fsrl::cli {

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
                  "actions")
      ->check(CLI::IsMember({"paper", "paper-crl"}))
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
      Model m = make_paper_model(
          a->layout == "paper" ? Decomposition::kDecentralized : Decomposition::kCentralized,
          a->kernel);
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
      std::fprintf(stderr, "error: %s\n", e.what());
      exit_code = kExitInvalid;
    }
  });
}

}  // namespace fsrl::cli
