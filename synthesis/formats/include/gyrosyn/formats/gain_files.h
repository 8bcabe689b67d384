// The file forms of a GainTable (gyrosyn/synthesis/gain_table.h). WriteGainFiles(table, DIR)
// writes, each file atomically:
//   gains.json  γ, its lower bound, the Lyapunov structure, γ mode, order, states, grid, rate,
//               solver summary, schedule = [{p, K, L}], verification verdicts, the conventional LQ
//               controller, plus what `gyrosyn verify` needs to re-run from the file alone:
//               plant.{A0, A1, B, C, Cv, pmax, ki, method, modes_per_plane, state_scale},
//               weights.{…}, synthesis.{grid_points, extra_speeds, solver}, rotor.{path, name},
//               lyapunov_solution.{X0, XP, Y0, YP, Z} (docs/formats.md has every key).
//   gains.mat   speeds (N×1), K (N×(nu·n), row k = K(p_k) row-major), L (N×(n·ny)), A0, A1, B,
//               C, Cv, gamma, gamma_lower_bound, lq_K, lq_L, lq_p.
//   gains.csv   one row per table speed: p, K_i_j…, L_i_j… (0-based indices).
//   gains.h     self-contained C99 header: the table, the plant matrices and
//               gyrosyn_gain_at(p, K, L) (compiles with cc -std=c99 -Wall -Werror).
#pragma once

#include <string>

#include <nlohmann/json.hpp>

#include "gyrosyn/synthesis/gain_table.h"

namespace gyrosyn::synthesis {

nlohmann::json GainTableToJson(const GainTable& table);
/// gains.json → stage_seconds: every stage's wall seconds and their total.
nlohmann::json StageSecondsToJson(const StageSeconds& stages);
/// Validates keys, types and shapes; throws std::invalid_argument "SOURCE: key 'K': …".
GainTable GainTableFromJson(const nlohmann::json& j, const std::string& source);
/// Reads DIR/gains.json (throws std::invalid_argument naming the file when unreadable/corrupt;
/// the JSON rules of gyrosyn/formats/json_input.h apply). A relative rotor.path is resolved
/// against the folder of the file.
GainTable ReadGainTable(const std::string& path);

/// The C header text of gains.h.
std::string GainTableCHeader(const GainTable& table);
/// Writes DIR/gains.{json,mat,csv,h} atomically (creates DIR). Throws std::runtime_error on I/O.
void WriteGainFiles(const GainTable& table, const std::string& dir);

}  // namespace gyrosyn::synthesis
