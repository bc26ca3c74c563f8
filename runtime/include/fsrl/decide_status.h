#pragma once
#include "fsrl/export.h"
/// @file
/// The outcome of a decision (fsrl::decide in policy.h, and the feature computation it starts
/// with). The C API's FSRL_* status codes have the same values.

namespace fsrl {

/// Outcome of a real-time call. Never an exception on the decision path.
enum class DecideStatus : int {
  kOk = 0,
  kWrongStateSize = 1,      ///< state has a different number of values than the model's dims
  kNonFiniteState = 2,      ///< a state value is NaN or infinite
  kBadDiscreteValue = 3,    ///< a discrete value is not an integer in [0, count)
  kWorkspaceMismatch = 4,   ///< the workspace was sized for a different layout
  kPluginFailed = 5,        ///< the basis plugin returned an error or no coverage
};

/// A short, static description of a status ("state value is NaN or infinite").
FSRL_API const char* to_string(DecideStatus status);

}  // namespace fsrl
