// The file forms of the deployment checks (gyrosyn/synthesis/deployment.h): the gains.json
// members `iso14839`, `sampled` and `perturbation`, the discrete part of gains.h
// (gyrosyn_step), and iso14839.png. docs/formats.md lists every key.
#pragma once

#include <string>

#include <nlohmann/json.hpp>

#include "gyrosyn/model/lpv_plant.h"
#include "gyrosyn/synthesis/deployment.h"
#include "gyrosyn/synthesis/gain_table.h"

namespace gyrosyn::synthesis {

/// {checked, peak, peak_db, zone, worst_speed, worst_axis ("h1"…), worst_axis_index,
/// worst_frequency, per_speed: [{p, peak, axis, frequency}]} (peak null when a loop is unstable).
nlohmann::json IsoMarginToJson(const IsoMargin& margin, int inputs, bool per_speed = true);
nlohmann::json SampledCheckToJson(const SampledCheck& check, int inputs);
nlohmann::json PerturbationToJson(const PerturbationSummary& summary, int inputs);
nlohmann::json MaxSampleTimeToJson(const MaxSampleTime& result, int inputs);
/// Adds `iso14839` (GS at the top level, `lq` inside), `sampled` (when a sample time was given:
/// sample_time, the discrete tables and their checks) and `perturbation` to a gains.json object.
void AddDeploymentJson(const GainTable& table, nlohmann::json* gains);
/// Reads back what `gyrosyn verify` needs: sampled.sample_time (the discrete tables are
/// re-derived from the continuous table, which determines them) and, when present,
/// verification_model.{kind, modes_per_plane, states, full_states} into
/// table->verification_model (full_states = 0: none recorded). Throws std::invalid_argument.
void ReadDeploymentJson(const nlohmann::json& gains, const std::string& source, GainTable* table);

/// C99 text of the discrete controllers for gains.h (empty when the table has none):
/// GYROSYN_TS, the tables gyrosyn_d_speeds, gyrosyn_Phi, gyrosyn_Gamma, gyrosyn_Ld, gyrosyn_Kd,
/// the LQ controller's gyrosyn_lq_*, and
///   void gyrosyn_step(double state[GYROSYN_STATE], const double y[GYROSYN_NY], double p,
///                     double u[GYROSYN_NU]);   /* u: apply now; state advanced */
///   void gyrosyn_lq_step(double state[GYROSYN_STATE], const double y[GYROSYN_NY],
///                        double u[GYROSYN_NU]);
std::string DiscreteControllerCText(const GainTable& table);

/// iso14839.png: top, the sensitivity peak against speed (GS, LQ, and the sampled GS loop when
/// there is one) with the zone limits 3, 4, 5; bottom, |S| of the worst axis against frequency
/// at the GS worst speed (GS and LQ). Returns false with `error` when gnuplot fails.
bool PlotIsoMargins(const GainTable& table, const model::LpvPlant& full,
                    const std::string& png_path, std::string* error);

}  // namespace gyrosyn::synthesis
