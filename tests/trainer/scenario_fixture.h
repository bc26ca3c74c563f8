#pragma once
// The scenario tests' fixture: a complete, valid kick scenario and helpers that load it with
// one piece replaced and return the error (scenario_test.cc, scenario_declarations_test.cc).
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fstream>
#include <string>
#include <vector>

#include "fsrl/environments/kick_environment.h"
#include "fsrl/scenario/scenario.h"
#include "test_util.h"

namespace fsrl::trainer::testing_scenario {

// A complete, valid scenario; tests replace one piece of it.
inline const char* const kValid = R"(scenario { name = "t", environment = "inwalk_kick" }
state {
  continuous { name = "rho", unit = "mm", min = 0, max = 800, cores = 15 },
  discrete { name = "phaseType", values = 2 },
}
agents {
  agent { name = "vx", unit = "mm/s", min = 0, max = 120, count = 4 },
  agent { name = "vy", unit = "mm/s", min = -50, max = 50, count = 3 },
  agent { name = "vtheta", unit = "deg/s", min = -30, max = 30, count = 3 },
}
function reset(rng, world)
  return { robot = { x = 2.5, y = 0, theta = math.pi }, ball = { x = 1.5, y = 0 }, target = { x = 0, y = 0 } }
end
function features(obs) return { 1000 * math.abs(obs.ball.x - obs.robot.x), obs.phase_type } end
function reward(obs, event) return -1 end
function terminal(obs, event) return event.touched end
)";

class ScenarioTest : public ::testing::Test {
 protected:
  std::string write(const std::string& text, const std::string& name = "s.lua") {
    const std::string path = dir_.file(name);
    std::ofstream(path) << text;
    return path;
  }
  std::string replaced(const std::string& from, const std::string& to) {
    std::string s = kValid;
    const auto at = s.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    return s.replace(at, from.size(), to);
  }
  // The error loading `text`, or "".
  std::string load_error(const std::string& text) {
    try {
      Scenario::load(write(text));
    } catch (const ScriptError& e) {
      return e.what();
    }
    return "";
  }
  // The error of one decision's calls with the scenario `text`, or "".
  std::string call_error(const std::string& text) {
    auto s = Scenario::load(write(text));
    KickEnvironment env(0);
    s->bind(env);
    Rng rng(1);
    try {
      s->reset(rng, env);
      s->observe(env);
      std::vector<double> state(s->spec().state.size());
      s->state(state);
      double reward[1];
      s->reward(reward);
      s->terminal();
    } catch (const ScriptError& e) {
      return e.what();
    }
    return "";
  }
  test::TempDir dir_;
};

}  // namespace fsrl::trainer::testing_scenario
