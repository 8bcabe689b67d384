// Shared fixtures of the simulation tests: the MBC500 stand-in, its full model, and gain tables
// built from frozen-speed LQ designs (lq.h) — a valid GainTable without running a synthesis.
#pragma once

#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "gyrosyn/model/lpv_plant.h"
#include "gyrosyn/model/reduction.h"
#include "gyrosyn/model/rotor.h"
#include "gyrosyn/synthesis/gain_table.h"
#include "gyrosyn/synthesis/lq.h"

namespace gyrosyn::synthesis::testing {

inline const model::RotorModel& DefaultRotor() {
  static const model::RotorModel rotor = model::AssembleRotor(model::DefaultRotorSpec());
  return rotor;
}

inline const model::LpvPlant& DefaultFullModel() {
  static const model::LpvPlant full = model::FullModel(DefaultRotor());
  return full;
}

/// The plant the test controllers are designed on: the default modal reduction (r = 3 modes per
/// plane, 12 states), so the full-model simulations see the truncated modes (spillover).
inline const model::LpvPlant& DesignPlant() {
  static const model::LpvPlant plant =
      model::ReduceRotor(DefaultRotor(), model::ReductionMethod::kModal, 3);
  return plant;
}

/// A gain table on `plant` whose rows are LQR + Kalman designs at `speeds`
/// (docs/synthesis.md#the-lmis, docs/synthesis.md#verification weights), with the conventional LQ
/// controller at `lq_speed`. Throws on a Riccati failure.
inline GainTable LqDesignTable(const model::LpvPlant& plant, const std::vector<double>& speeds,
                               double lq_speed = kConventionalSpeed) {
  GainTable t;
  t.plant = plant;
  t.speeds = speeds;
  t.grid = speeds;
  t.options.grid_points = static_cast<int>(speeds.size());
  for (double p : speeds) {
    const LqrDesign lqr = DesignLqr(plant, t.options.weights, p);
    const ObserverDesign obs = DesignObserver(plant, t.options.weights, p);
    if (!lqr.ok()) throw std::runtime_error(lqr.status.message());
    if (!obs.ok()) throw std::runtime_error(obs.status.message());
    t.K.push_back(lqr.K);
    t.L.push_back(obs.L);
  }
  const ConventionalLq lq = DesignConventionalLq(plant, t.options.weights, lq_speed);
  if (!lq.ok()) throw std::runtime_error(lq.status.message());
  t.lq.p = lq.p;
  t.lq.K = lq.K;
  t.lq.L = lq.L;
  const int n = plant.states(), nu = plant.inputs();
  t.solution.X0 = Eigen::MatrixXd::Identity(n, n);
  t.solution.XP = Eigen::MatrixXd::Zero(n, n);
  t.solution.Y0 = Eigen::MatrixXd::Zero(nu, n);
  t.solution.YP = Eigen::MatrixXd::Zero(nu, n);
  t.solution.Z = Eigen::MatrixXd::Identity(nu, nu);
  t.solver.name = "test";
  t.solver.status = "optimal";
  t.rotor_name = "mbc500";
  return t;
}

/// The same table with every K set to zero (observer kept): the open loop, unstable on the
/// AMB rotor at every speed.
inline GainTable ZeroGainTable(GainTable t) {
  for (auto& k : t.K) k.setZero();
  t.lq.K.setZero();
  return t;
}

}  // namespace gyrosyn::synthesis::testing
