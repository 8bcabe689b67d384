// The file forms of an LPV plant A(p) = A0 + p·A1 (gyrosyn/model/lpv_plant.h): the one JSON
// schema that plant.json (`gyrosyn reduce`) and the `plant` member of gains.json share, and the
// variables of plant.mat. Matrices are row-major nested lists (docs/formats.md).
#pragma once

#include <map>
#include <string>

#include <Eigen/Dense>
#include <nlohmann/json.hpp>

#include "gyrosyn/model/lpv_plant.h"

namespace gyrosyn::synthesis {

/// {method, modes_per_plane, states, inputs, outputs, pmax, ki, convention, A0, A1, B, C, Cv, Bd,
///  state_scale, position_states (0-based)}.
nlohmann::json PlantToJson(const model::LpvPlant& plant);
/// Reads PlantToJson's form back; `prefix` names the member in messages ("plant" → key
/// 'plant.A0'). Bd may be missing (older files). Throws std::invalid_argument
/// "SOURCE: key 'plant.B': …" on a missing key, a wrong type or inconsistent sizes.
model::LpvPlant PlantFromJson(const nlohmann::json& j, const std::string& source,
                              const std::string& prefix = "");
/// plant.mat: A0, A1, B, C, Cv, Bd, state_scale, position_states (1-based, for MATLAB), pmax, ki,
/// modes_per_plane.
std::map<std::string, Eigen::MatrixXd> PlantMatVariables(const model::LpvPlant& plant);

}  // namespace gyrosyn::synthesis
