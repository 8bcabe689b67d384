// gyrosyn verify: re-runs the docs/synthesis.md#verification checks from a gains.json file alone.
// Exit 0 when every closed loop is stable (verdict passed, or not_certified: the LMIs fail between
// grid points — reported, and an exit 1 with --strict), 1 when a reduced or full closed loop is
// unstable, 2 for an unreadable/corrupt file or a mismatched rotor. The deployment checks
// (docs/cli.md): the ISO 14839-3 margins of the GS and LQ loops on the full model (--strict also
// fails when the GS zone is worse than --max-zone, default B), the sampled loop (--sample-time or
// the file's sample time), the bearing-constant box (--perturb) and --max-sample-time.
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <iostream>
#include <optional>
#include <stdexcept>
#include <string>

#include "command.h"
#include "gyrosyn/formats/deployment_files.h"
#include "gyrosyn/formats/gain_files.h"
#include "gyrosyn/formats/verification_files.h"
#include "gyrosyn/model/lpv_plant.h"
#include "gyrosyn/model/rotor.h"
#include "gyrosyn/synthesis/deployment.h"
#include "gyrosyn/synthesis/verification.h"

namespace gyrosyn::cli {
namespace {

using namespace gyrosyn::synthesis;

// "ki=±10%,kx=±20%" (also "ki=10%", "ki=+-10%", "ki=0.1"; "none" = no box) → fractions.
void ParsePerturb(const std::string& text, double* ki, double* kx) {
  const std::string where = "command line: --perturb";
  *ki = *kx = 0.0;
  if (text == "none") return;
  size_t start = 0;
  while (start <= text.size()) {
    const size_t comma = text.find(',', start);
    const std::string item = text.substr(start, comma == std::string::npos ? comma : comma - start);
    const size_t eq = item.find('=');
    if (eq == std::string::npos) {
      throw std::invalid_argument(where + ": must be ki=±P%,kx=±P% (or none), got '" + text + "'");
    }
    const std::string name = item.substr(0, eq);
    std::string value = item.substr(eq + 1);
    for (const std::string& prefix : {std::string("±"), std::string("+-"), std::string("+")}) {
      if (value.rfind(prefix, 0) == 0) value = value.substr(prefix.size());
    }
    bool percent = !value.empty() && value.back() == '%';
    if (percent) value.pop_back();
    char* end = nullptr;
    const double x = std::strtod(value.c_str(), &end);
    if (value.empty() || end != value.c_str() + value.size() || !std::isfinite(x)) {
      throw std::invalid_argument(where + ": '" + item + "': the spread must be a number, got '" +
                                  value + "'");
    }
    const double fraction = percent ? x / 100.0 : x;
    if (!(fraction >= 0.0 && fraction <= 0.9)) {
      throw std::invalid_argument(where + ": '" + item + "': the spread must lie in [0, 90 %]");
    }
    if (name == "ki") {
      *ki = fraction;
    } else if (name == "kx") {
      *kx = fraction;
    } else {
      throw std::invalid_argument(where + ": '" + item + "': unknown constant '" + name +
                                  "' (expected ki or kx)");
    }
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
}

// --verification-modes: "auto" | "full" | an integer ≥ 1 (checked against the rotor later).
int ParseVerificationModes(const std::string& text) {
  if (text == "auto") return kVerificationModesAuto;
  if (text == "full") return kVerificationModesFull;
  char* end = nullptr;
  errno = 0;
  const long v = std::strtol(text.c_str(), &end, 10);
  if (text.empty() || *end != '\0' || errno == ERANGE || v < 1 || v > 100000) {
    throw std::invalid_argument(
        "command line: --verification-modes: must be an integer ≥ 1, auto or full, got '" + text +
        "'");
  }
  return static_cast<int>(v);
}

class VerifyCommand : public Command {
 public:
  void Configure(CLI::App& sub) override {
    sub.add_option("--gains", gains_, "gains.json written by `gyrosyn synth`")->required();
    sub.add_option("--rotor", rotor_,
                   "Rotor TOML for the full-model check (default: the one named in the file)");
    sub.add_flag("--json", json_, "Print the verification as JSON on stdout");
    sub.add_flag("--strict", strict_,
                 "Exit 1 also when the LMIs fail between grid points (verdict not_certified); "
                 "by default only an unstable closed loop exits 1; also when the GS ISO 14839-3 "
                 "zone (continuous or sampled loop) is worse than --max-zone");
    sub.add_option("--max-zone", max_zone_,
                   "Worst acceptable ISO 14839-3 zone (A|B|C|D, default B)")
        ->check(CLI::IsMember({"A", "B", "C", "D"}));
    sub.add_option("--perturb", perturb_,
                   "Bearing-constant box checked: ki=±P%,kx=±P% or none (default ki=±10%,kx=±20%)");
    sub.add_option("--sample-time", sample_time_,
                   "Verify the sampled loop at Ts, s (default: the file's sample time, if any)")
        ->check(CLI::Range(1e-9, 0.1));
    sub.add_flag("--max-sample-time", max_sample_time_,
                 "Bisect for the largest Ts with a stable sampled GS loop in zone ≤ --max-zone");
    sub.add_option("--verification-modes", verification_modes_,
                   "Model of the deployment checks: r_v modes per plane (r ≤ r_v ≤ 2n), full, or "
                   "auto (the full model up to 200 states, else max(2r, 12)); default: the model "
                   "the file records (verification_model), else auto; the full-model poles are "
                   "always checked");
    sub.add_option("--full-poles", full_poles_,
                   "With a reduced verification model, where check 3 computes the full model's "
                   "poles: grid (every 10th dense speed, the worst speeds and every speed the "
                   "verification model leaves undecided) or all (every dense speed); default: "
                   "what the file records, else grid")
        ->check(CLI::IsMember(FullPolesNames()));
  }

  int Run() override {
    const GainTable table = ReadGainTable(gains_);
    const std::string rotor_path = rotor_.empty() ? table.rotor_path : rotor_;
    const model::RotorSpec spec = model::LoadRotorSpecOrDefault(rotor_path);
    const model::RotorModel rotor = model::AssembleRotor(spec);
    const model::LpvPlant full = model::FullModel(rotor);
    if (full.inputs() != table.inputs() || full.outputs() != table.outputs()) {
      throw std::invalid_argument(
          (rotor_path.empty() ? spec.source : rotor_path) + ": rotor does not match " + gains_ +
          ": expected " + std::to_string(table.inputs()) + " inputs and " +
          std::to_string(table.outputs()) + " outputs, the rotor has " +
          std::to_string(full.inputs()) + " and " + std::to_string(full.outputs()));
    }
    // The deployment checks' model (docs/synthesis.md#verification-model): the flag's, else
    // the one the file records, else auto.
    const VerificationModelReport& stored = table.verification_model;
    const int requested = !verification_modes_.empty() ? ParseVerificationModes(verification_modes_)
                          : stored.full_states == 0    ? kVerificationModesAuto
                          : stored.reduced             ? stored.modes_per_plane
                                                       : kVerificationModesFull;
    if (requested >= 1) {
      const std::string rule = VerificationModesRule(requested, rotor, table.plant.modes_per_plane);
      if (!rule.empty()) {
        throw std::invalid_argument(
            (verification_modes_.empty()
                 ? gains_ + ": key 'verification_model.modes_per_plane' (the model it was "
                            "checked on; --verification-modes chooses another): "
                 : std::string("command line: --verification-modes: ")) +
            rule);
      }
    }
    const int modes = VerificationModes(requested, rotor, table.plant.modes_per_plane);
    std::optional<model::LpvPlant> verification;
    if (modes > 0) verification = VerificationPlant(rotor, modes);
    const model::LpvPlant& truth = verification ? *verification : full;
    const FullPoles full_poles = !full_poles_.empty() ? ParseFullPoles(full_poles_)
                                 : stored.reduced && stored.full_states != 0
                                     ? ParseFullPoles(stored.full_poles)
                                     : FullPoles::kGrid;
    // The nominal loops once, for check 3 and the ISO margins alike.
    const NominalLoops nominal = CheckNominalLoops(
        table, full, nullptr, 1, verification ? &*verification : nullptr, full_poles);
    const FullModelPoles poles = nominal.poles();
    VerificationOptions vopts;
    vopts.full_poles = &poles;
    const VerificationReport rep = VerifyGainTable(table, &full, vopts);
    // --- deployment checks ---
    double ki = 0.0, kx = 0.0;
    ParsePerturb(perturb_, &ki, &kx);
    const IsoZone max_zone = ParseIsoZone(max_zone_);
    DeploymentSettings deployment;
    deployment.perturb_ki = ki;
    deployment.perturb_kx = kx;
    deployment.verification_modes = requested;
    deployment.full_poles = full_poles;
    if (sample_time_ > 0.0) {
      deployment.sample_time = sample_time_;
    } else if (!table.sampled.empty()) {
      deployment.sample_time = table.sampled.gs.sample_time;
    }
    GainTable checked = table;
    RunDeploymentChecks(deployment, rotor, full, &checked, nullptr, &nominal);
    MaxSampleTime max_ts;
    if (max_sample_time_) {
      max_ts = FindMaxSampleTime(
          checked, truth, DenseVerificationSpeeds(checked.plant.pmax, checked.options.grid_points),
          max_zone);
    }
    const bool zone_ok =
        static_cast<int>(checked.iso_gs.zone) <= static_cast<int>(max_zone) &&
        (checked.sampled.empty() ||
         (checked.sampled.gs_check.stable &&
          static_cast<int>(checked.sampled.gs_check.iso.zone) <= static_cast<int>(max_zone)));
    if (json_) {
      nlohmann::json j = VerificationToJson(rep);
      j["gains"] = gains_;
      j["rotor"] = {{"path", rotor_path}, {"name", spec.name}};
      j["stored"] = {{"lmi_min_eig", table.verification.lmi_min_eig},
                     {"reduced_max_real", table.verification.reduced_max_real},
                     {"full_max_real", table.verification.full_max_real},
                     {"full_stable", table.verification.full_stable}};
      nlohmann::json deploy;
      AddDeploymentJson(checked, &deploy);
      for (auto& [key, value] : deploy.items()) j[key] = value;
      j["max_zone"] = max_zone_;
      j["zone_ok"] = zone_ok;
      if (max_sample_time_) j["max_sample_time"] = MaxSampleTimeToJson(max_ts, table.inputs());
      std::cout << j.dump(2) << "\n";
    } else {
      std::cout << "gyrosyn verify: " << gains_ << " (" << table.plant.method
                << " r = " << table.plant.modes_per_plane << ", " << table.states()
                << " states, γ = " << table.gamma << ") against rotor " << spec.name << "\n"
                << rep.Report() << DeploymentReport(checked);
      if (max_sample_time_) std::cout << "  " << max_ts.message << "\n";
      if (!zone_ok) {
        std::cout << "  ISO 14839-3: GS zone worse than " << max_zone_
                  << (strict_ ? " (--strict: exit 1)" : "") << "\n";
      }
    }
    if (strict_) return rep.passed() && zone_ok ? kExitOk : kExitFailed;
    return rep.verdict() == "failed" ? kExitFailed : kExitOk;
  }

 private:
  std::string gains_, rotor_;
  bool json_ = false;
  bool strict_ = false;
  std::string max_zone_ = "B";
  std::string perturb_ = "ki=±10%,kx=±20%";
  double sample_time_ = 0.0;
  bool max_sample_time_ = false;
  std::string verification_modes_;  ///< empty: as the file records, else auto
  std::string full_poles_;          ///< empty: as the file records, else grid
};

}  // namespace

GYROSYN_REGISTER_COMMAND("verify", "Re-run the verification checks of a gains.json file",
                         VerifyCommand);

}  // namespace gyrosyn::cli
