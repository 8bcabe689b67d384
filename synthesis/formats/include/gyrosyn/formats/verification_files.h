// Verification results as files (gyrosyn/synthesis/verification.h holds the results).
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "gyrosyn/synthesis/verification.h"

namespace gyrosyn::synthesis {

/// The report as JSON: passed, verdict, dense_points, the LMI, reduced and full-model results,
/// lq.{checked, full_max_real, full_stable, full_unstable_speeds} and points = [{p, …}].
nlohmann::json VerificationToJson(const VerificationReport& report);

/// A PNG of the report (gnuplot): top, the largest real part of the closed-loop eigenvalues vs
/// speed (reduced plant with GS, full model with GS and with the conventional LQ controller;
/// above zero = unstable); bottom, the LMIs' minimum eigenvalue (scaled coordinates) with the
/// synthesis grid points `grid` marked. Returns false with `error` set when gnuplot fails.
bool PlotVerification(const VerificationReport& report, const std::vector<double>& grid,
                      const std::string& png_path, std::string* error);

}  // namespace gyrosyn::synthesis
