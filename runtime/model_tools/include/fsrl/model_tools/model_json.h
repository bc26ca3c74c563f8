#pragma once
// What a model holds, as JSON (`fsrl-runtime inspect --json`, Python's Policy.inspect()): the
// schema and version, the state dimensions, the basis, each agent's actions and output ranges,
// the features, the weights' size, the provenance and the number of golden examples.

#include <nlohmann/json.hpp>

#include "fsrl/model.h"

namespace fsrl {

nlohmann::json model_json(const Model& model);

}  // namespace fsrl
