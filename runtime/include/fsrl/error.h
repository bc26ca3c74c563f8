#pragma once
/// @file
/// The one exception type of the fsrl runtime. Only loading, validation and construction throw;
/// the decision path never does (it returns a DecideStatus).

#include <stdexcept>
#include <string>
#include "fsrl/export.h"

namespace fsrl {

/// Thrown for bad input (a malformed model file, a broken plugin, an invalid layout). The message
/// names what is wrong: the file, the field or symbol, the offending value and the rule.
class FSRL_API Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace fsrl
