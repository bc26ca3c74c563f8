#include "fsrl/trainer/environment.h"

#include "fsrl/trainer/kick_environment.h"
#include "fsrl/trainer/mountain_car_3d.h"

namespace fsrl::trainer {

std::unique_ptr<Environment> make_environment(const std::string& name, double decision_period) {
  if (name == "inwalk_kick") return std::make_unique<KickEnvironment>(decision_period);
  if (name == "mountain_car_3d") {
    if (decision_period != 0) {
      throw ScriptError("environment 'mountain_car_3d' decides every step: leave decision out");
    }
    return std::make_unique<MountainCar3D>();
  }
  throw ScriptError("unknown environment '" + name + "' (known: inwalk_kick, mountain_car_3d)");
}

}  // namespace fsrl::trainer
