#pragma once
// The project's scenario scripts, as the trainer tests find them.
#include <string>

namespace fsrl::trainer {

inline const std::string kScripts = FSRL_SCRIPTS_DIR;
inline const std::string kKick = kScripts + "/inwalk_kick.lua";

}  // namespace fsrl::trainer
