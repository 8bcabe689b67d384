// Files and plots of `gyrosyn model` (docs/rotors.md): mode shapes along the shaft and the
// undamped critical-speed map, each as a CSV (the numbers) with a gnuplot PNG beside it.
// PNGs are optional (gnuplot may be missing); CSVs are always written, atomically.
#pragma once

#include <string>
#include <vector>

#include "gyrosyn/model/modal_analysis.h"
#include "gyrosyn/model/rotor.h"

namespace gyrosyn::synthesis {

/// `F.png` → `F.csv` (and any other name → name + ".csv").
std::string CsvPathBeside(const std::string& png_path);

/// Mode-shape CSV, one row per node: x (m), then per mode k = 1..m the signed orbit semi-major
/// axis `mode<k>_orbit` (sign against the node of largest orbit, see model::ModeOrbits) and the
/// normalised complex displacements `mode<k>_h_re, mode<k>_h_im, mode<k>_v_re, mode<k>_v_im`.
std::vector<std::string> ModeShapeCsvHeader(int modes);
std::vector<std::vector<double>> ModeShapeCsvRows(const model::RotorModel& rotor,
                                                  const std::vector<model::RotorMode>& modes);

/// Gnuplot script: signed orbit amplitude along the shaft for each mode (key: frequency and
/// whirl), with the AMBs, sensors, disks and passive supports marked on the axis.
std::string ModeShapeGnuplotScript(const std::string& csv_path, const model::RotorModel& rotor,
                                   const std::vector<model::RotorMode>& modes, double speed);

/// Critical-speed-map CSV: `stiffness` (N/m), `critical_1` … `critical_m` (rad/s; empty cells are
/// written as NaN when fewer exist at that stiffness).
std::vector<std::string> CriticalSpeedMapCsvHeader(int count);
std::vector<std::vector<double>> CriticalSpeedMapCsvRows(const model::CriticalSpeedMap& map,
                                                         int count);

/// Gnuplot script: the critical speeds against support stiffness on log–log axes, the rotor's
/// actual support stiffness (if any) and p_max marked.
std::string CriticalSpeedMapGnuplotScript(const std::string& csv_path,
                                          const model::CriticalSpeedMap& map, int count,
                                          double pmax);

}  // namespace gyrosyn::synthesis
