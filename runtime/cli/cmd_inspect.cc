// fsrl-runtime inspect: what a model file holds, as text or JSON.
#include <cstdio>
#include <nlohmann/json.hpp>

#include "commands.h"
#include "fsrl/model_tools/model_json.h"
#include "fsrl/untrusted_load.h"
#include "fsrl/error.h"
#include "fsrl/model_file.h"
#include "fsrl/text.h"

namespace fsrl::cli {
namespace {

void print_text(const std::string& path, const nlohmann::json& j) {
  std::printf("model %s (%s v%d)\n", escape_text(path).c_str(), kModelSchemaName,
              j["schema_version"].get<int>());
  std::printf("state space: %zu dimensions, %zu features\n", j["state"].size(),
              j["features"].get<std::size_t>());
  for (const auto& s : j["state"]) {
    if (s["kind"] == "continuous") {
      std::printf("  %-12s continuous %10g .. %-10g %-6s %3d cores\n",
                  s["name"].get<std::string>().c_str(), s["min"].get<double>(),
                  s["max"].get<double>(), s["unit"].get<std::string>().c_str(),
                  s["count"].get<int>());
    } else {
      std::printf("  %-12s discrete   %d values\n", s["name"].get<std::string>().c_str(),
                  s["count"].get<int>());
    }
  }
  const auto& b = j["basis"];
  std::printf("basis: kernel '%s', sigma %g, width %g (units of centre spacing), %s\n",
              b["kernel"].get<std::string>().c_str(), b["sigma"].get<double>(),
              b["width"].get<double>(), b["normalised"].get<bool>() ? "normalised" : "unnormalised");
  std::printf("agents: %zu (%s)\n", j["agents"].size(),
              j["agents"].size() == 1 ? "centralized" : "decentralized");
  for (const auto& a : j["agents"]) {
    std::printf("  %-8s %5zu actions:", a["name"].get<std::string>().c_str(),
                a["actions"].get<std::size_t>());
    for (std::size_t p = 0; p < a["outputs"].size(); ++p) {
      std::printf(" %s %g..%g %s", a["outputs"][p].get<std::string>().c_str(),
                  a["ranges"][p][0].get<double>(), a["ranges"][p][1].get<double>(),
                  a["output_units"][p].get<std::string>().c_str());
    }
    if (a["observes"].size() < j["state"].size()) {  // version 2: its own features
      std::string seen;
      for (const auto& name : a["observes"]) seen += (seen.empty() ? "" : ", ") + name.get<std::string>();
      std::printf("; observes %s (%zu features)", seen.c_str(), a["features"].get<std::size_t>());
    }
    std::printf("\n");
  }
  std::printf("weights: %.3f MB float32\n",
              static_cast<double>(j["weights_bytes"].get<std::size_t>()) / 1e6);
  std::printf("golden examples: %zu\n", j["golden_examples"].get<std::size_t>());
  if (j.contains("provenance")) {
    std::printf("provenance:\n");
    for (const auto& [k, v] : j["provenance"].items()) {
      std::printf("  %-16s %s\n", k.c_str(), v.is_string() ? v.get<std::string>().c_str()
                                                           : v.dump().c_str());
    }
  }
}

}  // namespace

void add_inspect(CLI::App& app, int& exit_code) {
  auto* cmd = app.add_subcommand("inspect", "Show what a model file holds.");
  auto model = std::make_shared<std::string>();
  auto json = std::make_shared<bool>(false);
  auto isolation = std::make_shared<Isolation>();
  cmd->add_option("model", *model, "model file (.h5)")->required();
  cmd->add_flag("--json", *json, "print JSON instead of text");
  add_isolation_options(cmd, *isolation);
  cmd->callback([=, &exit_code] {
    try {
      const DeployOptions options = deploy_options(*isolation, false);
      const auto j = model_json(isolation->in_process ? read_model_file(*model) : stage_model(*model, options).model);
      if (*json) {
        std::printf("%s\n", j.dump(2, ' ', false, nlohmann::json::error_handler_t::replace).c_str());
      } else {
        print_text(*model, j);
      }
      exit_code = kExitOk;
    } catch (const Error& e) {
      print_error("invalid", e.what());
      exit_code = kExitInvalid;
    }
  });
}

}  // namespace fsrl::cli
