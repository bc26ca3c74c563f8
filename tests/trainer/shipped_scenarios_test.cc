// Every scenario shipped in scripts/ loads, binds to its environment and runs a few steps (the
// modules they import, *_common.lua, are not scenarios).
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include "fsrl/run/scenario_stepper.h"
#include "scripts.h"

namespace fsrl::trainer {
namespace {

std::vector<std::string> shipped() {
  std::vector<std::string> out;
  for (const auto& e : std::filesystem::directory_iterator(kScripts)) {
    const std::string name = e.path().filename().string();
    if (e.path().extension() == ".lua" && name.find("_common.lua") == std::string::npos) out.push_back(e.path().string());
  }
  std::sort(out.begin(), out.end());
  return out;
}

TEST(ShippedScenariosTest, EachLoadsBindsAndSteps) {
  const auto scenarios = shipped();
  EXPECT_GE(scenarios.size(), 12u);
  for (const std::string& path : scenarios) {
    SCOPED_TRACE(path);
    ScenarioStepper stepper(path, 1);
    stepper.reset();
    std::vector<std::int64_t> actions(stepper.action_counts().size(), 0);
    for (int i = 0; i < 5; ++i) {
      const auto r = stepper.step(actions);
      if (r.terminated || r.truncated) break;
    }
    std::vector<double> metrics(stepper.metric_names().size());
    stepper.metrics(metrics);
    for (const double m : metrics) EXPECT_TRUE(std::isfinite(m));
  }
}

}  // namespace
}  // namespace fsrl::trainer
