#include "gyrosyn/formats/plant_files.h"

#include <cmath>

#include "gyrosyn/formats/output.h"
#include "json_fields.h"

namespace gyrosyn::synthesis {

using namespace internal;

nlohmann::json PlantToJson(const model::LpvPlant& plant) {
  json j;
  j["method"] = plant.method;
  j["modes_per_plane"] = plant.modes_per_plane;
  j["states"] = plant.states();
  j["inputs"] = plant.inputs();
  j["outputs"] = plant.outputs();
  j["pmax"] = plant.pmax;
  j["ki"] = plant.ki;
  j["convention"] =
      "x' = (A0 + p A1) x + B u + Bd f_unbalance, y = C x, y' = Cv x; p in rad/s, u = currents "
      "[i_h...; i_v...] (A), y = sensor displacements [y_h; y_v] (m)";
  j["A0"] = MatrixToJson(plant.A0);
  j["A1"] = MatrixToJson(plant.A1);
  j["B"] = MatrixToJson(plant.B);
  j["C"] = MatrixToJson(plant.C);
  j["Cv"] = MatrixToJson(plant.Cv);
  j["Bd"] = MatrixToJson(plant.Bd);
  j["state_scale"] = VectorToJson(plant.state_scale);
  j["position_states"] = plant.position_states;
  return j;
}

model::LpvPlant PlantFromJson(const nlohmann::json& j, const std::string& source,
                              const std::string& prefix) {
  model::LpvPlant plant;
  plant.A0 = Matrix(j, "A0", source, prefix);
  plant.A1 = Matrix(j, "A1", source, prefix);
  plant.B = Matrix(j, "B", source, prefix);
  plant.C = Matrix(j, "C", source, prefix);
  plant.Cv = Matrix(j, "Cv", source, prefix);
  if (j.contains("Bd")) plant.Bd = Matrix(j, "Bd", source, prefix);
  plant.pmax = Number(j, "pmax", source, prefix);
  plant.ki = Number(j, "ki", source, prefix);
  plant.method = String(j, "method", source, prefix);
  plant.modes_per_plane = Integer(j, "modes_per_plane", source, prefix);
  const std::string dot = prefix.empty() ? "" : prefix + ".";
  const std::vector<double> scale = Numbers(j, "state_scale", source, prefix);
  plant.state_scale = Eigen::Map<const Eigen::VectorXd>(scale.data(), scale.size());
  for (double x : Numbers(j, "position_states", source, prefix)) {
    if (x < 0 || x != std::floor(x) || x >= static_cast<double>(plant.A0.rows())) {
      Fail(source, dot + "position_states", "must be state indices in [0, n)");
    }
    plant.position_states.push_back(static_cast<int>(x));
  }
  const Eigen::Index n = plant.A0.rows();
  if (plant.A0.cols() != n || plant.A1.rows() != n || plant.A1.cols() != n) {
    Fail(source, dot + "A1",
         "A0 and A1 must be square and of one size, got " + Shape(plant.A0) + " and " +
             Shape(plant.A1));
  }
  if (plant.B.rows() != n) Fail(source, dot + "B", "must have " + std::to_string(n) + " rows");
  if (plant.C.cols() != n) Fail(source, dot + "C", "must have " + std::to_string(n) + " columns");
  if (plant.Bd.size() != 0 && plant.Bd.rows() != n) {
    Fail(source, dot + "Bd", "must have " + std::to_string(n) + " rows");
  }
  return plant;
}

std::map<std::string, Eigen::MatrixXd> PlantMatVariables(const model::LpvPlant& plant) {
  const auto scalar = [](double v) { return Eigen::MatrixXd::Constant(1, 1, v); };
  Eigen::MatrixXd positions(static_cast<int>(plant.position_states.size()), 1);
  for (int i = 0; i < positions.rows(); ++i) positions(i, 0) = plant.position_states[i] + 1;
  return {{"A0", plant.A0},
          {"A1", plant.A1},
          {"B", plant.B},
          {"C", plant.C},
          {"Cv", plant.Cv},
          {"Bd", plant.Bd},
          {"state_scale", plant.state_scale},
          {"position_states", positions},  // 1-based (MATLAB)
          {"pmax", scalar(plant.pmax)},
          {"ki", scalar(plant.ki)},
          {"modes_per_plane", scalar(plant.modes_per_plane)}};
}

}  // namespace gyrosyn::synthesis
