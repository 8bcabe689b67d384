// Mode-shape and critical-speed-map files of `gyrosyn model` (see model_plots.h).
#include "gyrosyn/formats/model_plots.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

namespace gyrosyn::synthesis {
namespace {

// Gnuplot single-quoted string (a quote is doubled).
std::string Quoted(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("''") : std::string(1, c);
  return out + "'";
}

// A data block "NAME << EOD / x,0 / EOD" of points on the axis (comma separated, as the CSV).
void AxisBlock(std::ostringstream& gp, const std::string& name, const std::vector<double>& x) {
  gp << "$" << name << " << EOD\n";
  for (double v : x) gp << v << ",0\n";  // the datafile separator is a comma
  gp << "EOD\n";
}

std::vector<double> Positions(const model::RotorModel& rotor, const std::vector<int>& nodes) {
  std::vector<double> x;
  for (int node : nodes) x.push_back(rotor.node_positions[node - 1]);
  return x;
}

}  // namespace

std::string CsvPathBeside(const std::string& png_path) {
  const size_t slash = png_path.find_last_of('/');
  const size_t dot = png_path.find_last_of('.');
  if (dot != std::string::npos && (slash == std::string::npos || dot > slash)) {
    return png_path.substr(0, dot) + ".csv";
  }
  return png_path + ".csv";
}

std::vector<std::string> ModeShapeCsvHeader(int modes) {
  std::vector<std::string> header{"x"};
  for (int k = 1; k <= modes; ++k) {
    const std::string m = "mode" + std::to_string(k) + "_";
    for (const char* col : {"orbit", "h_re", "h_im", "v_re", "v_im"}) header.push_back(m + col);
  }
  return header;
}

std::vector<std::vector<double>> ModeShapeCsvRows(const model::RotorModel& rotor,
                                                  const std::vector<model::RotorMode>& modes) {
  std::vector<std::vector<model::NodeOrbit>> orbits;
  for (const model::RotorMode& m : modes) orbits.push_back(model::ModeOrbits(m));
  std::vector<std::vector<double>> rows;
  for (int i = 0; i < rotor.nodes; ++i) {
    std::vector<double> row{rotor.node_positions[i]};
    for (size_t k = 0; k < modes.size(); ++k) {
      const model::RotorMode& m = modes[k];
      row.push_back(orbits[k][i].signed_major);
      row.push_back(m.shape_h[2 * i].real());
      row.push_back(m.shape_h[2 * i].imag());
      row.push_back(m.shape_v[2 * i].real());
      row.push_back(m.shape_v[2 * i].imag());
    }
    rows.push_back(std::move(row));
  }
  return rows;
}

std::string ModeShapeGnuplotScript(const std::string& csv_path, const model::RotorModel& rotor,
                                   const std::vector<model::RotorMode>& modes, double speed) {
  std::ostringstream gp;
  gp.precision(10);
  const double x0 = rotor.node_positions.minCoeff(), x1 = rotor.node_positions.maxCoeff();
  const double pad = 0.03 * std::max(x1 - x0, 1e-3);
  gp << "set datafile separator ','\n"
     << "set title "
     << Quoted("Mode shapes of '" + rotor.spec.name + "' at p = " +
               [&] {
                 std::ostringstream s;
                 s.precision(6);
                 s << speed;
                 return s.str();
               }() +
               " rad/s (signed orbit semi-major axis)")
     << " noenhanced\n"
     << "set xlabel 'axial position x [m]'\n"
     << "set ylabel 'normalised amplitude'\n"
     << "set grid\nset key outside right top\n"
     << "set xrange [" << x0 - pad << ":" << x1 + pad << "]\n"
     << "set yrange [-1.15:1.15]\n"
     << "set xzeroaxis lt -1\n";
  std::vector<double> disks, supports;
  for (const model::DiskSpec& d : rotor.spec.disks) {
    disks.push_back(rotor.node_positions[d.node - 1]);
  }
  for (const model::SupportSpec& s : rotor.spec.supports) {
    supports.push_back(rotor.node_positions[s.node - 1]);
  }
  const std::vector<int>& sensor_nodes =
      rotor.spec.sensor_elements.empty() ? rotor.spec.bearing_elements : rotor.spec.sensor_elements;
  const std::string file = Quoted(csv_path) + " skip 1";
  const char* colours[] = {"#c0392b", "#2e86c1", "#27ae60", "#8e44ad",
                           "#d35400", "#16a085", "#7f8c8d", "#2c3e50"};
  std::vector<std::string> clauses;
  for (size_t k = 0; k < modes.size(); ++k) {
    const model::RotorMode& m = modes[k];
    std::ostringstream title, clause;
    title.precision(5);
    title << k + 1 << ": " << m.frequency << " rad/s, " << model::ToString(m.whirl);
    if (m.damping_ratio < -1e-9) title << ", unstable";
    clause << file << " using 1:" << 2 + 5 * k << " with linespoints lw 2 pt 7 ps 0.4 lc rgb '"
           << colours[k % 8] << "' title " << Quoted(title.str());
    clauses.push_back(clause.str());
  }
  // Markers on the axis; empty groups are left out (gnuplot warns on empty data).
  struct Group {
    const char* name;
    std::vector<double> x;
    const char* style;
  };
  const Group groups[] = {
      {"disk", disks, "pt 5 ps 2.2 lc rgb '#555555' title 'disk'"},
      {"support", supports, "pt 11 ps 2.0 lc rgb '#000000' title 'support'"},
      {"amb", Positions(rotor, rotor.spec.bearing_elements),
       "pt 9 ps 2.0 lc rgb '#e67e22' title 'AMB'"},
      {"sensor", Positions(rotor, sensor_nodes),
       "pt 2 ps 1.6 lw 2 lc rgb '#1abc9c' title 'sensor'"},
  };
  for (const Group& g : groups) {
    if (g.x.empty()) continue;
    AxisBlock(gp, g.name, g.x);
    clauses.push_back(std::string("$") + g.name + " using 1:2 with points " + g.style);
  }
  gp << "plot ";
  for (size_t i = 0; i < clauses.size(); ++i) {
    gp << clauses[i] << (i + 1 < clauses.size() ? ", \\\n     " : "\n");
  }
  return gp.str();
}

std::vector<std::string> CriticalSpeedMapCsvHeader(int count) {
  std::vector<std::string> header{"stiffness"};
  for (int k = 1; k <= count; ++k) header.push_back("critical_" + std::to_string(k));
  return header;
}

std::vector<std::vector<double>> CriticalSpeedMapCsvRows(const model::CriticalSpeedMap& map,
                                                         int count) {
  std::vector<std::vector<double>> rows;
  for (size_t i = 0; i < map.stiffness.size(); ++i) {
    std::vector<double> row{map.stiffness[i]};
    for (int k = 0; k < count; ++k) {
      row.push_back(k < static_cast<int>(map.speeds[i].size())
                        ? map.speeds[i][k]
                        : std::numeric_limits<double>::quiet_NaN());
    }
    rows.push_back(std::move(row));
  }
  return rows;
}

std::string CriticalSpeedMapGnuplotScript(const std::string& csv_path,
                                          const model::CriticalSpeedMap& map, int count,
                                          double pmax) {
  std::ostringstream gp;
  gp.precision(10);
  std::string nodes;
  for (int n : map.nodes) nodes += (nodes.empty() ? "" : ", ") + std::to_string(n);
  gp << "set datafile separator ','\n"
     << "set title "
     << Quoted("Undamped critical-speed map (isotropic springs at nodes " + nodes + ")") << "\n"
     << "set xlabel 'support stiffness k [N/m]'\n"
     << "set ylabel 'critical speed [rad/s]'\n"
     << "set logscale xy\nset grid xtics ytics mxtics mytics\nset key left top\n";
  if (!map.stiffness.empty()) {
    gp << "set xrange [" << map.stiffness.front() << ":" << map.stiffness.back() << "]\n";
  }
  if (map.actual_stiffness > 0.0) {
    gp << "set arrow from " << map.actual_stiffness << ", graph 0 to " << map.actual_stiffness
       << ", graph 1 nohead dt 2 lw 1.5 lc rgb '#000000'\n"
       << "set label 'rotor supports' at " << map.actual_stiffness
       << ", graph 0.95 left offset 0.5,0\n";
  }
  const std::string file = Quoted(csv_path) + " skip 1";
  gp << "plot ";
  const char* colours[] = {"#c0392b", "#2e86c1", "#27ae60", "#8e44ad",
                           "#d35400", "#16a085", "#7f8c8d", "#2c3e50"};
  for (int k = 0; k < count; ++k) {
    gp << file << " using 1:" << k + 2 << " with lines lw 2 lc rgb '" << colours[k % 8]
       << "' title 'critical speed " << k + 1 << "', \\\n     ";
  }
  gp << pmax << " with lines dt 3 lw 1.5 lc rgb '#000000' title 'p_{max}'\n";
  return gp.str();
}

}  // namespace gyrosyn::synthesis
