// Verification results as files: the JSON form (gains.json `verification`, `verify --json`)
// and verification.png.
#include "gyrosyn/formats/verification_files.h"

#include <algorithm>
#include <sstream>
#include <string>

#include "gyrosyn/formats/output.h"

namespace gyrosyn::synthesis {

nlohmann::json VerificationToJson(const VerificationReport& r) {
  nlohmann::json j;
  j["passed"] = r.passed();
  j["verdict"] = r.verdict();
  j["dense_points"] = r.points.size();
  j["lmi_min_eig"] = r.lmi_min_eig;
  j["lmi_ok"] = r.lmi_ok;
  j["lmi_violation_speeds"] = r.lmi_violation_speeds;
  j["reduced_max_real"] = r.reduced_max_real;
  j["reduced_stable"] = r.reduced_stable;
  j["reduced_unstable_speeds"] = r.reduced_unstable_speeds;
  j["full_checked"] = r.full_checked;
  j["full_max_real"] = r.full_max_real;
  j["full_stable"] = r.full_stable;
  j["full_unstable_speeds"] = r.full_unstable_speeds;
  j["lq"] = {{"checked", r.lq_checked},
             {"full_max_real", r.lq_full_max_real},
             {"full_stable", r.lq_full_stable},
             {"full_unstable_speeds", r.lq_unstable_speeds}};
  nlohmann::json pts = nlohmann::json::array();
  for (const auto& p : r.points) {
    pts.push_back({{"p", p.p},
                   {"lmi1_min_eig", p.lmi1_min_eig},
                   {"lmi2_min_eig", p.lmi2_min_eig},
                   {"reduced_max_real", p.reduced_max_real},
                   {"full_max_real", p.full_max_real},
                   {"lq_full_max_real", p.lq_full_max_real}});
  }
  j["points"] = pts;
  return j;
}

bool PlotVerification(const VerificationReport& report, const std::vector<double>& grid,
                      const std::string& png_path, std::string* error) {
  if (report.points.empty()) {
    if (error) *error = "no verification points to plot";
    return false;
  }
  std::ostringstream s;
  s.precision(10);
  // Inline data blocks: p, reduced GS, full GS, full LQ, min LMI eigenvalue.
  s << "$loops << EOD\n";
  for (const SpeedVerification& pt : report.points) {
    s << pt.p << " " << pt.reduced_max_real << " "
      << (report.full_checked ? std::to_string(pt.full_max_real) : std::string("NaN")) << " "
      << (report.lq_checked ? std::to_string(pt.lq_full_max_real) : std::string("NaN")) << " "
      << std::min(pt.lmi1_min_eig, pt.lmi2_min_eig) << "\n";
  }
  s << "EOD\n$grid << EOD\n";
  for (double p : grid) s << p << " 0\n";
  s << "EOD\n"
    << "set multiplot layout 2,1\nset grid\nset key outside right\n"
    << "set title 'Verification: closed-loop stability (max Re > 0 = unstable)'\n"
    << "set ylabel 'max Re λ (1/s)'\n"
    << "plot 0 with lines lc rgb '#888888' notitle, "
    << "$loops using 1:2 with lines lw 1.5 lc rgb '#2ca02c' title 'reduced, GS', "
    << "$loops using 1:3 with lines lw 1.5 lc rgb '#1f77b4' title 'full, GS', "
    << "$loops using 1:4 with lines lw 1.5 dt 2 lc rgb '#d62728' title 'full, LQ'\n"
    << "set title 'LMI minimum eigenvalue on the dense grid (< 0 = violated)'\n"
    << "set xlabel 'rotor speed p (rad/s)'\nset ylabel 'min eigenvalue'\n"
    << "plot 0 with lines lc rgb '#888888' notitle, "
    << "$loops using 1:5 with lines lw 1.5 lc rgb '#9467bd' title 'LMI1/LMI2', "
    << "$grid using 1:2 with points pt 7 ps 0.6 lc rgb '#000000' title 'grid points'\n"
    << "unset multiplot\n";
  return RenderGnuplotPng(png_path, s.str(), error, 1000, 700);
}

}  // namespace gyrosyn::synthesis
