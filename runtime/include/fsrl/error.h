#pragma once
/// @file
/// The error vocabulary of every part of fsrl (runtime, sim, trainer). In the runtime only
/// loading, validation and construction throw; the decision path never does (it returns a
/// DecideStatus). Header-only and C++17, so that parts which do not link the runtime (the
/// simulator, built as C++17 for Simbody) throw the same types.
///
/// Kinds, where callers need to tell them apart: Error itself is bad input; UsageError a call
/// against a documented precondition (a bug in the caller); the trainer adds ScriptError (a bad
/// scenario script or task, fsrl/learning/record.h).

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

/// Thrown for a call out of order or against a documented precondition (World::step before
/// reset, an environment registered twice): the caller's bug, not bad input.
class FSRL_API UsageError : public Error {
 public:
  using Error::Error;
};

}  // namespace fsrl
