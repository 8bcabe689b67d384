// gyrosyn run: the whole pipeline and a report (issue 5, the README's main job).
//
// For each rotor (the job's rotor, or by default the MBC500 stand-in and the heavy-disk rotor) it
// runs, as child processes of this same executable so that every step is exactly the subcommand a
// user would run by hand:
//   model --json --campbell   → DIR/<rotor>/model.json, campbell.csv/.png      (Table 1)
//   synth --modes-per-plane auto (unless the job fixes r)
//                              → gains.{json,mat,csv,h}      (order search, γ, bound, checks)
//   reduce --modes-per-plane R --bode-speed 628 --compare-conventional
//                              → plant.*, bode.*, reduction.json   (Fig. 3, at the chosen R)
//   simulate --controller both → runup.*, unbalance_response.*, simulation.json (Figs. 4, 5)
// and then writes DIR/report.md from those JSON artefacts, opening with a table of the paper's
// claims (Table 1, Figs. 3–5) and whether each was reproduced. A failed step is reported in the
// report and makes the exit code 1; the remaining steps of that rotor are skipped.
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "command.h"
#include "gyrosyn/formats/json_input.h"
#include "gyrosyn/formats/markdown.h"
#include "gyrosyn/formats/output.h"
#include "gyrosyn/jobs/job.h"
#include "gyrosyn/model/rotor.h"

namespace gyrosyn::cli {
namespace {

// A rotor's name as one folder name: letters, digits, '.', '_' and '-' kept, everything else
// (path separators, newlines, markup) replaced by '_'; never "", "." or "..".
std::string FolderName(const std::string& name) {
  std::string out;
  for (unsigned char c : name) {
    out += (std::isalnum(c) || c == '.' || c == '_' || c == '-') ? static_cast<char>(c) : '_';
  }
  if (out.empty() || out.find_first_not_of('.') == std::string::npos) out = "rotor_" + out;
  return out.substr(0, 100);
}

namespace fs = std::filesystem;
using nlohmann::json;

constexpr double kBodeSpeed = 628.0;  // rad/s, the paper's Fig. 3
constexpr int kPaperOrder = 3;        // modes per plane of both of the paper's examples
const double kPaperTable1[] = {1042.0, 2306.0, 3896.0, 4817.0};

std::string Fmt(const char* format, double x) {
  char buf[64];
  std::snprintf(buf, sizeof buf, format, x);
  return buf;
}

/// Runs this executable with `args`; stdout goes to `stdout_path` (atomically) when non-empty,
/// else to our stdout. Returns the child's exit code (127 when it could not start).
// `verdict_code` (0 = none): a further exit code that is a result, not a failure (verify's 1).
int RunSelf(const std::vector<std::string>& args, const std::string& stdout_path,
            int verdict_code = 0) {
  std::cout.flush();
  std::fflush(stdout);
  const std::string tmp =
      stdout_path.empty() ? "" : stdout_path + ".tmp." + std::to_string(::getpid());
  const pid_t pid = ::fork();
  if (pid < 0) return 127;
  if (pid == 0) {
    if (!tmp.empty()) {
      std::FILE* f = std::fopen(tmp.c_str(), "w");
      if (!f) ::_exit(127);
      ::dup2(fileno(f), STDOUT_FILENO);
    }
    std::vector<char*> argv;
    static char self[] = "gyrosyn";
    argv.push_back(self);
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    ::execv("/proc/self/exe", argv.data());
    ::_exit(127);
  }
  int status = 0;
  ::waitpid(pid, &status, 0);
  const int code = WIFEXITED(status) ? WEXITSTATUS(status) : 128;
  if (!tmp.empty()) {
    std::error_code ec;
    if (code == 0 || (verdict_code != 0 && code == verdict_code)) {
      fs::rename(tmp, stdout_path, ec);
    } else {
      fs::remove(tmp, ec);
    }
  }
  return code;
}

json ReadJson(const fs::path& path) {
  try {
    return synthesis::ReadJsonInputFile(path.string(), "step output");
  } catch (const std::exception&) {
    return json();
  }
}

double Num(const json& j, const char* key, double fallback = std::nan("")) {
  return j.contains(key) && j[key].is_number() ? j[key].get<double>() : fallback;
}

struct RotorRun {
  std::string name;
  std::string title;
  fs::path dir;
  std::string failed_step;  ///< empty when every step succeeded
  int failed_code = 0;
};

class RunCommand : public Command {
 public:
  void Configure(CLI::App& sub) override {
    sub.add_option("--job", job_,
                   "Job file (TOML, docs/formats.md); default: every key at its default and "
                   "reduction.modes_per_plane = \"auto\"");
    sub.add_option("--out", out_, "Output folder for the report and all artefacts")
        ->capture_default_str();
    sub.add_option("--grid", grid_, "Override the synthesis grid (≥ 2; smaller = faster)");
    sub.add_option("--solver", solver_, "Override the SDP solver");
    sub.footer(
        "Without a rotor in the job, runs the MBC500 stand-in and the heavy-disk rotor (the "
        "paper's two simulations). Writes OUT/report.md linking every plot and table.");
  }

  int Run() override {
    const synthesis::JobSpec job = synthesis::LoadJobFileOrDefault(job_);  // validates early
    if (grid_ != 0 && grid_ < 2) {
      throw std::invalid_argument("command line: --grid: must be an integer ≥ 2, got " +
                                  std::to_string(grid_));
    }
    synthesis::EnsureDirectory(out_);

    std::vector<RotorRun> runs;
    if (job.rotor.empty()) {
      runs.push_back(
          {"mbc500", "MBC500 stand-in (paper Fig. 4)", fs::path(out_) / "mbc500", "", 0});
      runs.push_back({"mbc500_heavy", "Heavy-disk rotor (paper Fig. 5)",
                      fs::path(out_) / "mbc500_heavy", "", 0});
    } else {
      const model::RotorSpec spec = model::LoadRotorSpec(job.rotor);
      runs.push_back(
          {spec.name, "Rotor " + spec.name, fs::path(out_) / FolderName(spec.name), "", 0});
    }

    for (RotorRun& run : runs) {
      synthesis::EnsureDirectory(run.dir.string());
      const std::string rotor_file = (run.dir / "rotor.toml").string();
      if (job.rotor.empty()) {
        synthesis::WriteFileAtomic(rotor_file,
                                   std::string(run.name == "mbc500" ? model::DefaultRotorToml()
                                                                    : model::HeavyDiskRotorToml()));
      } else {
        fs::copy_file(job.rotor, rotor_file, fs::copy_options::overwrite_existing);
      }
      std::cout << "== " << run.title << " → " << run.dir.string() << "\n" << std::flush;
      RunSteps(job, rotor_file, &run);
    }

    WriteReport(runs);
    std::cout << "wrote " << (fs::path(out_) / "report.md").string() << "\n";
    for (const auto& r : runs) {
      if (!r.failed_step.empty()) return kExitFailed;
    }
    return kExitOk;
  }

 private:
  void RunSteps(const synthesis::JobSpec& job, const std::string& rotor, RotorRun* run) {
    const std::string dir = run->dir.string();
    auto step = [&](const std::string& name, const std::vector<std::string>& args,
                    const std::string& stdout_path = "", int verdict_code = 0) {
      if (!run->failed_step.empty()) return;
      std::cout << "-- " << name << "\n" << std::flush;
      const int code = RunSelf(args, stdout_path, verdict_code);
      if (code != 0 && code != verdict_code) {
        run->failed_step = name;
        run->failed_code = code;
        std::cout << "-- " << name << " FAILED (exit " << code << ")\n";
      }
    };
    step("model", {"model", "--rotor", rotor, "--json", "--campbell", dir + "/campbell.csv"},
         dir + "/model.json");
    std::vector<std::string> synth = {"synth", "--rotor", rotor, "--out", dir};
    if (!job_.empty()) synth.insert(synth.begin() + 1, {"--job", job_});
    // The order: the job's r if it gives one, else the automatic search.
    if (job.origins.count("reduction.modes_per_plane") == 0) {
      synth.insert(synth.end(), {"--modes-per-plane", "auto"});
    }
    if (grid_ != 0) synth.insert(synth.end(), {"--grid", std::to_string(grid_)});
    if (!solver_.empty()) synth.insert(synth.end(), {"--solver", solver_});
    step("synth", synth);
    // Fig. 3 at the order the synthesis used.
    int order = job.design.reduction.modes_per_plane;
    const json gains = ReadJson(run->dir / "gains.json");
    if (gains.contains("modes_per_plane") && gains["modes_per_plane"].is_number_integer()) {
      order = gains["modes_per_plane"].get<int>();
    }
    step("reduce",
         {"reduce", "--rotor", rotor, "--method", model::ToString(job.design.reduction.method),
          "--modes-per-plane", std::to_string(order), "--bode-speed", Fmt("%g", kBodeSpeed),
          "--compare-conventional", "--out", dir});
    // The paper's order too, when the search chose another (Fig. 3 at r = 3).
    if (order != kPaperOrder) {
      step("reduce (r = 3)",
           {"reduce", "--rotor", rotor, "--method", model::ToString(job.design.reduction.method),
            "--modes-per-plane", std::to_string(kPaperOrder), "--bode-speed", Fmt("%g", kBodeSpeed),
            "--compare-conventional", "--out", dir + "/paper_order"});
    }
    std::vector<std::string> sim = {"simulate",
                                    "--gains",
                                    dir + "/gains.json",
                                    "--rotor",
                                    rotor,
                                    "--controller",
                                    synthesis::ToString(job.simulation.controller),
                                    "--accel",
                                    Fmt("%.17g", job.simulation.acceleration),
                                    "--out",
                                    dir};
    if (job.simulation.current_limit > 0) {
      sim.insert(sim.end(), {"--current-limit", Fmt("%.17g", job.simulation.current_limit)});
    }
    step("simulate", sim);
    // ISO 14839-3 margins, bearing-constant box and the largest safe sample time (verify).
    step(
        "deployment",
        {"verify", "--gains", dir + "/gains.json", "--rotor", rotor, "--max-sample-time", "--json"},
        dir + "/deployment.json", /*verdict_code=*/1);  // 1 = an unstable loop: a result
  }

  // ISO 14839-3 section of one rotor, from DIR/deployment.json (`verify --max-sample-time
  // --json`); empty when the step did not run.
  static std::string DeploymentSection(const fs::path& d) {
    const json dep = ReadJson(d / "deployment.json");
    if (dep.is_null() || !dep.contains("iso14839")) return "";
    std::ostringstream md;
    auto margin = [](const json& m) {
      if (!m.value("checked", false)) return std::string("| — | — | — | — |");
      const json& peak = m["peak"];
      return "| " + (peak.is_number() ? Fmt("%.3f", peak.get<double>()) : std::string("∞")) +
             " | " + m.value("zone", "?") + " | " + Fmt("%.1f", Num(m, "worst_speed")) + " | " +
             m.value("worst_axis", "?") + " |";
    };
    md << "### ISO 14839-3 stability margin (full model)\n\n"
       << "Peak sensitivity over the AMB axes (loop broken at one actuator input, the others "
          "closed) and all verification speeds; zones A < 3, B < 4, C < 5, D.\n\n"
       << "| controller | peak \\|S\\| | zone | worst p [rad/s] | axis |\n"
       << "|---|---|---|---|---|\n"
       << "| GS " << margin(dep["iso14839"]) << "\n"
       << "| LQ " << margin(dep["iso14839"]["lq"]) << "\n\n";
    if (dep.contains("perturbation") && dep["perturbation"].value("checked", false)) {
      const json& b = dep["perturbation"];
      md << "Bearing constants ki ±" << Fmt("%g", 100 * Num(b, "ki")) << " %, kx ±"
         << Fmt("%g", 100 * Num(b, "kx")) << " %:\n\n| corner | GS | LQ |\n|---|---|---|\n";
      for (const json& c : b["corners"]) {
        auto cell = [](const json& x) {
          if (!x.value("stable", false)) return std::string("**unstable**");
          const json& m = x["iso14839"];
          return Fmt("%.3f", Num(m, "peak")) + " (" + m.value("zone", "?") + ")";
        };
        md << "| " << c.value("name", "?") << " | " << cell(c["gs"]) << " | " << cell(c["lq"])
           << " |\n";
      }
      md << "\nWorst corner: GS " << b.value("worst_gs", "?") << ", LQ " << b.value("worst_lq", "?")
         << ".\n\n";
    }
    if (dep.contains("max_sample_time")) {
      const json& t = dep["max_sample_time"];
      md << "Largest sample time (one-sample delay, exact ZOH) with a stable sampled GS loop in "
            "zone ≤ "
         << t.value("max_zone", "B") << ": "
         << (t.value("found", false) ? Fmt("%.4g", 1e6 * Num(t, "sample_time")) + " µs"
                                     : t.value("message", std::string("not found")))
         << ".\n\n";
    }
    md << Image(d, "iso14839.png", "ISO 14839-3 sensitivity") << "\n";
    return md.str();
  }

  static std::string Image(const fs::path& dir, const std::string& file, const std::string& alt) {
    if (!fs::exists(dir / file)) return "*(" + alt + ": plot not produced; see the step's log)*\n";
    return "![" + alt + "](" + (dir.filename() / file).string() + ")\n";
  }

  // What the artefacts of one rotor say about the paper's claims (NaN / false when missing).
  struct RotorFacts {
    std::vector<double> flexible;  ///< horizontal free–free flexible frequencies, rad/s
    int order = 0;                 ///< modes per plane of the gains (0: no gains)
    bool searched = false;         ///< the order came from the automatic search
    double modal_error = NAN, conventional_error = NAN;
    int modal_states = 0, conventional_states = 0, full_states = 0;
    double paper_modal_error = NAN, paper_conventional_error = NAN;  ///< at r = 3 when r ≠ 3
    bool have_gains = false, gs_full_stable = false, lq_full_stable = false;
    double gs_full_max_real = NAN, lq_full_max_real = NAN, lq_speed = NAN;
    bool have_sim = false, gs_diverged = false, lq_diverged = false;
    double gs_peak = NAN, lq_peak = NAN, gs_peak_speed = NAN, lq_peak_speed = NAN;
    double gs_max = NAN, gs_max_speed = NAN;  ///< whole run-up
    std::string order_table;                  ///< markdown rows of the order search
  };

  static RotorFacts ReadFacts(const fs::path& d) {
    RotorFacts f;
    const json model = ReadJson(d / "model.json");
    if (model.contains("free_free") && model["free_free"].contains("horizontal")) {
      for (const auto& w : model["free_free"]["horizontal"]) {
        if (w.is_number() && w.get<double>() > 1.0) f.flexible.push_back(w.get<double>());
      }
    }
    const json red = ReadJson(d / "reduction.json");
    if (red.contains("band_error") && red["band_error"].is_object()) {
      f.modal_error = Num(red["band_error"], red.value("method", "modal").c_str());
      f.conventional_error = Num(red["band_error"], "conventional");
      f.modal_states = red["reduced_states"].value(red.value("method", "modal"), 0);
      f.conventional_states = red["reduced_states"].value("conventional", 0);
      f.full_states = red["reduced_states"].value("full", 0);
    }
    const json paper = ReadJson(d / "paper_order" / "reduction.json");
    if (paper.contains("band_error") && paper["band_error"].is_object()) {
      f.paper_modal_error = Num(paper["band_error"], paper.value("method", "modal").c_str());
      f.paper_conventional_error = Num(paper["band_error"], "conventional");
    }
    const json gains = ReadJson(d / "gains.json");
    if (gains.is_object() && gains.contains("verification")) {
      f.have_gains = true;
      f.order = gains.value("modes_per_plane", 0);
      const json& v = gains["verification"];
      f.gs_full_stable = v.value("full_stable", false);
      f.gs_full_max_real = Num(v, "full_max_real");
      f.lq_full_stable = gains["lq"].value("full_stable", false);
      f.lq_full_max_real = Num(gains["lq"], "full_max_real");
      f.lq_speed = Num(gains["lq"], "p");
      if (gains.contains("order_selection") && gains["order_selection"].is_array()) {
        f.searched = true;
        std::ostringstream rows;
        for (const auto& t : gains["order_selection"]) {
          rows << "| " << t.value("modes_per_plane", 0) << " | "
               << (t["gamma"].is_number() ? Fmt("%.6g", t["gamma"].get<double>()) : "—") << " | "
               << (t["full_max_real"].is_number() ? Fmt("%.4g", t["full_max_real"].get<double>())
                                                  : "—")
               << " | " << (t.value("full_stable", false) ? "**yes**" : "no") << " | "
               << Fmt("%.2f", Num(t, "seconds")) << " | "
               << (t.value("warm_started", false) ? "yes" : "no") << " | "
               << t.value("note", std::string()) << " |\n";
        }
        f.order_table = rows.str();
      }
    }
    const json sim = ReadJson(d / "simulation.json");
    if (sim.contains("controllers") && sim["controllers"].is_object()) {
      f.have_sim = true;
      const json& c = sim["controllers"];
      if (c.contains("gs")) {
        f.gs_diverged = c["gs"].value("diverged", false);
        f.gs_peak = Num(c["gs"], "window_peak_displacement");
        f.gs_peak_speed = Num(c["gs"], "window_peak_speed");
        f.gs_max = Num(c["gs"], "peak_displacement");
        f.gs_max_speed = Num(c["gs"], "peak_speed");
      }
      if (c.contains("lq")) {
        f.lq_diverged = c["lq"].value("diverged", false);
        f.lq_peak = Num(c["lq"], "window_peak_displacement");
        f.lq_peak_speed = Num(c["lq"], "window_peak_speed");
      }
    }
    return f;
  }

  // The table "the paper's claims" (only for the default pair of rotors, which the claims are
  // about): one row per claim with gyrosyn's numbers and the verdict.
  static std::string ClaimsTable(const RotorFacts& light, const RotorFacts& heavy) {
    std::ostringstream md;
    md << "## The paper's claims\n\n"
       << "| claim (paper) | gyrosyn | verdict |\n|---|---|---|\n";
    // Table 1.
    {
      std::ostringstream got;
      double worst = light.flexible.size() >= 4 ? 0.0 : NAN;
      for (size_t k = 0; k < 4 && k < light.flexible.size(); ++k) {
        got << (k ? ", " : "") << Fmt("%.2f", light.flexible[k]);
        worst = std::max(worst, std::abs(light.flexible[k] - kPaperTable1[k]) / kPaperTable1[k]);
      }
      md << "| Table 1: MBC500 free–free frequencies 1042, 2306, 3896, 4817 rad/s | " << got.str()
         << " rad/s (largest deviation " << Fmt("%.3f", 100.0 * worst) << " %) | "
         << (std::isfinite(worst) && worst < 5e-3 ? "reproduced" : "**not reproduced**") << " |\n";
    }
    // Fig. 3: the proposed (speed-independent) reduction about as accurate as the conventional
    // fixed-speed one, same number of states, at p = 628 rad/s.
    for (const RotorFacts* f : {&light, &heavy}) {
      const bool mbc = f == &light;
      md << "| Fig. 3: proposed reduction as accurate as the conventional one ("
         << (mbc ? "MBC500" : "heavy disk") << ", band 10–2000 rad/s at 628 rad/s) | ";
      if (!std::isfinite(f->modal_error) || !std::isfinite(f->conventional_error)) {
        md << "no reduction.json | **not run** |\n";
        continue;
      }
      // "As accurate": not worse than the conventional reduction by more than a factor 2, or
      // both below 1 % of the peak gain.
      auto as_accurate = [](double proposed, double conventional) {
        return proposed <= 2.0 * conventional || (proposed < 1e-2 && conventional < 1e-2);
      };
      const bool full = f->full_states > 0 && f->modal_states == f->full_states;
      const bool at_paper = f->order == kPaperOrder;
      if (!at_paper && std::isfinite(f->paper_modal_error)) {
        md << "r = 3: proposed " << Fmt("%.2e", f->paper_modal_error) << ", conventional "
           << Fmt("%.2e", f->paper_conventional_error) << "; ";
      }
      md << "r = " << f->order << " (" << f->modal_states << " states"
         << (full ? ", = the full model" : "") << "): proposed " << Fmt("%.2e", f->modal_error)
         << ", conventional " << Fmt("%.2e", f->conventional_error) << " | ";
      const bool ok_chosen = as_accurate(f->modal_error, f->conventional_error);
      const bool ok_paper =
          at_paper ? ok_chosen
                   : std::isfinite(f->paper_modal_error) &&
                         as_accurate(f->paper_modal_error, f->paper_conventional_error);
      std::string verdict;
      if (ok_paper) {
        verdict = "reproduced";
      } else if (ok_chosen && !full) {
        verdict = "reproduced only at r = " + std::to_string(f->order);
      } else {
        const double e = at_paper ? f->modal_error : f->paper_modal_error;
        const double c = at_paper ? f->conventional_error : f->paper_conventional_error;
        verdict = "**not reproduced** at r = 3 (proposed error " + Fmt("%.1f", e / c) +
                  "× the conventional)";
        if (full) verdict += "; at r = " + std::to_string(f->order) + " both are the full model";
      }
      md << verdict << " |\n";
    }
    // Fig. 4: MBC500, GS ≈ LQ (both stable, similar peaks at the first critical speed).
    {
      const RotorFacts& f = light;
      md << "| Fig. 4: MBC500, GS and LQ(" << Fmt("%.0f", f.lq_speed)
         << " rad/s) both pass the first critical speed with about the same amplitude | ";
      if (!f.have_gains || !f.have_sim) {
        md << "missing artefacts | **not run** |\n";
      } else {
        const double ratio = f.gs_peak / f.lq_peak;
        md << "r = " << f.order << "; full model: GS max Re λ " << Fmt("%.3g", f.gs_full_max_real)
           << ", LQ " << Fmt("%.3g", f.lq_full_max_real) << " s⁻¹; run-up peak near the "
           << "critical speed GS " << Fmt("%.2f", 1e6 * f.gs_peak) << " µm at "
           << Fmt("%.0f", f.gs_peak_speed) << " rad/s" << (f.gs_diverged ? " (diverged)" : "")
           << ", LQ " << Fmt("%.2f", 1e6 * f.lq_peak) << " µm at " << Fmt("%.0f", f.lq_peak_speed)
           << " rad/s" << (f.lq_diverged ? " (diverged)" : "") << " (GS/LQ " << Fmt("%.2f", ratio)
           << ") | ";
        const bool ok = f.gs_full_stable && f.lq_full_stable && !f.gs_diverged && !f.lq_diverged &&
                        std::isfinite(ratio) && ratio > 0.75 && ratio < 1.25;
        md << (ok ? (f.order == 3 ? "reproduced"
                                  : "reproduced only at r = " + std::to_string(f.order))
                  : "**not reproduced**")
           << " |\n";
      }
    }
    // Fig. 5: heavy disk, GS stable and passes the critical speed, LQ does not.
    {
      const RotorFacts& f = heavy;
      md << "| Fig. 5: heavy disk, GS stable through the critical speed, LQ("
         << Fmt("%.0f", f.lq_speed) << " rad/s) unstable | ";
      if (!f.have_gains) {
        md << "no gains (synthesis failed: no order gave a stable GS loop, see the console) | "
              "**not reproduced** |\n";
      } else {
        md << "r = " << f.order << (f.searched ? " (order search)" : "")
           << "; full model: GS max Re λ " << Fmt("%.3g", f.gs_full_max_real) << " s⁻¹ ("
           << (f.gs_full_stable ? "stable" : "unstable") << "), LQ "
           << Fmt("%.3g", f.lq_full_max_real) << " s⁻¹ ("
           << (f.lq_full_stable ? "stable" : "unstable") << ")";
        if (f.have_sim) {
          md << "; run-up: GS "
             << (f.gs_diverged ? "diverged"
                               : "passes, peak " + Fmt("%.2f", 1e6 * f.gs_max) + " µm at " +
                                     Fmt("%.0f", f.gs_max_speed) + " rad/s")
             << ", LQ "
             << (f.lq_diverged ? "diverged"
                               : "passes, peak " + Fmt("%.2f", 1e6 * f.lq_peak) + " µm");
        }
        md << " | ";
        const bool ok = f.gs_full_stable && !f.lq_full_stable && f.have_sim && !f.gs_diverged;
        md << (ok ? (f.order == 3 ? "reproduced"
                                  : "reproduced only at r = " + std::to_string(f.order) +
                                        " (the paper used r = 3)")
                  : "**not reproduced**")
           << " |\n";
      }
    }
    md << "\nThe paper designs both examples with r = 3 modes per plane. gyrosyn chooses r by "
          "its order search (the smallest order keeping every plane mode below p_max, raised "
          "until the gain-scheduled loop is stable on the full model with margin); where that "
          "is not 3 the verdict says so.\n\n";
    return md.str();
  }

  void WriteReport(const std::vector<RotorRun>& runs) const {
    std::ostringstream md;
    md << "# gyrosyn run report\n\n"
       << "The pipeline (model → order search and synthesis → reduction check → run-up) on "
       << runs.size() << " rotor(s). Every number below is read "
       << "from the JSON artefacts in the rotor folders; every plot is a PNG beside them.\n\n";
    if (runs.size() == 2 && runs[0].name == "mbc500" && runs[1].name == "mbc500_heavy") {
      md << ClaimsTable(ReadFacts(runs[0].dir), ReadFacts(runs[1].dir));
    }
    std::vector<std::string> differences;
    for (const RotorRun& run : runs) {
      const fs::path& d = run.dir;
      md << "## " << synthesis::MarkdownText(run.title) << "\n\n";
      if (!run.failed_step.empty()) {
        md << "**Step `" << run.failed_step << "` failed (exit " << run.failed_code
           << ")**; later steps were skipped. Run it by hand for the message.\n\n";
        differences.push_back(run.name + ": step " + run.failed_step + " failed");
      }
      const json model = ReadJson(d / "model.json");
      if (!model.is_null()) {
        md << "### Model (paper Table 1)\n\n| mode | paper [rad/s] | gyrosyn horizontal free–free "
              "[rad/s] |\n|---|---|---|\n";
        std::vector<double> flex;
        if (model.contains("free_free") && model["free_free"].contains("horizontal")) {
          for (const auto& w : model["free_free"]["horizontal"]) {
            if (w.is_number() && w.get<double>() > 1.0) flex.push_back(w.get<double>());
          }
        }
        for (size_t k = 0; k < flex.size() && k < 4; ++k) {
          md << "| " << k + 3 << " | "
             << (run.name == "mbc500" ? Fmt("%.0f", kPaperTable1[k]) : "—") << " | "
             << Fmt("%.2f", flex[k]) << " |\n";
        }
        if (model.contains("bearings")) {
          const json& b = model["bearings"];
          md << "\nMass " << Fmt("%.5f", Num(model, "mass"))
             << " kg; AMB ki = " << Fmt("%.4g", Num(b, "ki"))
             << " N/A, kx_h = " << Fmt("%.5g", Num(b, "kx_h"))
             << " N/m, kx_v = " << Fmt("%.5g", Num(b, "kx_v")) << " N/m, vertical steady current "
             << Fmt("%.5f", Num(b, "steady_current_v")) << " A.\n\n";
        }
        md << Image(d, "campbell.png", "Campbell diagram") << "\n";
      }
      const json red = ReadJson(d / "reduction.json");
      if (!red.is_null()) {
        md << "### Reduction at p = " << Num(red, "bode_speed") << " rad/s (paper Fig. 3)\n\n"
           << "Band error max|H − H_r| / max|H| over 10–2000 rad/s, left horizontal current → "
              "left horizontal sensor:\n\n| model | states | band error |\n|---|---|---|\n";
        if (red.contains("band_error")) {
          for (const auto& [name, err] : red["band_error"].items()) {
            const int states = red["reduced_states"].value(name, 0);
            md << "| " << name << " | " << states << " | " << Fmt("%.3e", err.get<double>())
               << " |\n";
          }
        }
        md << "\n" << Image(d, "bode.png", "Bode diagram") << "\n";
      }
      const RotorFacts facts = ReadFacts(d);
      if (!facts.order_table.empty()) {
        md << "### Order search (modes_per_plane = auto)\n\n"
           << "Accepted: the first order whose gain-scheduled loop on the full model is stable "
              "with margin at every verification speed. Chosen r = "
           << facts.order << ".\n\n"
           << "| r | γ | full-model max Re λ [1/s] | accepted | seconds | warm start | note |\n"
              "|---|---|---|---|---|---|---|\n"
           << facts.order_table << "\n";
      }
      const json gains = ReadJson(d / "gains.json");
      if (!gains.is_null()) {
        const double gamma = Num(gains, "gamma"), lb = Num(gains, "gamma_lower_bound");
        const json& v = gains["verification"];
        const json& s = gains["solver"];
        md << "### Gain-scheduled synthesis\n\n| quantity | value |\n|---|---|\n"
           << "| γ (guaranteed bound) | " << Fmt("%.8g", gamma) << " |\n"
           << "| pointwise-LQR lower bound | " << Fmt("%.8g", lb) << " |\n"
           << "| gap (γ − lb)/lb | " << Fmt("%.2f", 100.0 * (gamma - lb) / lb) << " % |\n"
           << "| Lyapunov / γ mode | " << gains.value("lyapunov", "?") << " / "
           << gains.value("gamma_mode", "?") << " |\n"
           << "| states / grid points | " << gains.value("states", 0) << " / "
           << gains["grid"].size() << " |\n"
           << "| solver | " << s.value("name", "?") << ", " << s.value("status", "?") << ", "
           << Fmt("%.2f", Num(s, "seconds")) << " s, " << s.value("iterations", 0)
           << " iterations |\n"
           << "| LMI min eigenvalue (dense grid) | " << Fmt("%.3e", Num(v, "lmi_min_eig")) << " |\n"
           << "| reduced closed loop max Re λ | " << Fmt("%.4g", Num(v, "reduced_max_real"))
           << " s⁻¹ |\n"
           << "| full-model closed loop max Re λ | " << Fmt("%.4g", Num(v, "full_max_real"))
           << " s⁻¹ |\n";
        const bool full_stable = v.value("full_stable", false);
        const bool lq_stable = gains["lq"].value("full_stable", false);
        md << "| full model stable (GS) | " << (full_stable ? "yes" : "**NO — spillover**")
           << " |\n| full model stable (LQ at " << Num(gains["lq"], "p") << " rad/s) | "
           << (lq_stable ? "yes" : "**NO**") << " |\n\n";
        if (!full_stable) {
          md << "> **Warning:** the gain-scheduled controller designed on the reduced plant "
                "destabilises the full model at some speeds (spillover of truncated modes). "
                "The paper does not report this.\n\n";
          differences.push_back(run.name + ": GS controller unstable on the full model");
        }
        if (!lq_stable) {
          differences.push_back(
              run.name + ": conventional LQ controller unstable on the full model" +
              (run.name == "mbc500_heavy" ? " (what the paper's Fig. 5 claims)" : ""));
        }
      }
      const json sim = ReadJson(d / "simulation.json");
      if (!sim.is_null() && sim.contains("controllers")) {
        md << "### Run-up " << Num(sim, "p0") << " → " << Num(sim, "p1") << " rad/s at "
           << Num(sim, "acceleration") << " rad/s² (paper Figs. 4/5)\n\n"
           << "| controller | diverged | peak left-h displacement [µm] | at p [rad/s] | peak "
              "near 1st critical [µm] | at p [rad/s] | peak current [A] |\n"
              "|---|---|---|---|---|---|---|\n";
        double gs_peak = NAN, lq_peak = NAN;
        bool any_diverged = false;
        for (const auto& [name, c] : sim["controllers"].items()) {
          md << "| " << name << " | " << (c.value("diverged", false) ? "**yes**" : "no") << " | "
             << Fmt("%.3f", 1e6 * Num(c, "peak_displacement")) << " | "
             << Fmt("%.0f", Num(c, "peak_speed")) << " | "
             << Fmt("%.3f", 1e6 * Num(c, "window_peak_displacement")) << " | "
             << Fmt("%.0f", Num(c, "window_peak_speed")) << " | "
             << Fmt("%.4f", Num(c, "peak_current")) << " |\n";
          if (name == "gs") gs_peak = Num(c, "window_peak_displacement");
          if (name == "lq") lq_peak = Num(c, "window_peak_displacement");
          if (c.value("diverged", false))
            differences.push_back(run.name + ": " + name + " run-up diverged");
        }
        md << "\n"
           << Image(d, "runup.png", "Run-up displacement vs speed")
           << Image(d, "unbalance_response.png", "Frozen-speed unbalance response") << "\n";
        if (std::isfinite(gs_peak) && std::isfinite(lq_peak) && lq_peak > 0.0 && !any_diverged) {
          md << "Near the first critical speed the GS controller's peak is "
             << Fmt("%.1f", 100.0 * gs_peak / lq_peak) << " % of the LQ controller's.\n\n";
          if (gs_peak > lq_peak) {
            differences.push_back(run.name +
                                  ": GS peak near the first critical speed exceeds the LQ peak "
                                  "(the paper claims GS reduces it)");
          }
        }
      }
      md << DeploymentSection(d);
      md << "Artefacts: `" << d.filename().string() << "/` (rotor.toml, model.json, campbell.csv, "
         << "plant.json/.mat, bode.csv, reduction.json, gains.json/.mat/.csv/.h, runup.csv, "
            "unbalance_response.csv, simulation.json).\n\n";
    }
    md << "## Where the results differ from the paper's claims\n\n";
    if (differences.empty()) {
      md << "Nothing flagged: every controller is stable on the full model and the GS peak near "
            "the first critical speed is below the LQ peak.\n";
    } else {
      for (const auto& d : differences) md << "- " << synthesis::MarkdownText(d) << "\n";
    }
    synthesis::WriteFileAtomic((fs::path(out_) / "report.md").string(), md.str());
  }

  std::string job_;
  std::string out_ = "out";
  std::string solver_;
  int grid_ = 0;
};

}  // namespace

GYROSYN_REGISTER_COMMAND("run", "The whole pipeline on the default rotors and a report (report.md)",
                         RunCommand);

}  // namespace gyrosyn::cli
