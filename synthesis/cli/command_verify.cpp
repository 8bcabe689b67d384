// gyrosyn verify: re-runs the SPEC §6 checks from a gains.json file alone.
// Exit 0 when every closed loop is stable (verdict passed, or not_certified: the LMIs fail between
// grid points — reported, and an exit 1 with --strict), 1 when a reduced or full closed loop is
// unstable, 2 for an unreadable/corrupt file or a mismatched rotor.
#include <iostream>
#include <stdexcept>
#include <string>

#include "command.h"
#include "gyrosyn/formats/gain_files.h"
#include "gyrosyn/formats/verification_files.h"
#include "gyrosyn/model/lpv_plant.h"
#include "gyrosyn/model/rotor.h"
#include "gyrosyn/synthesis/verification.h"

namespace gyrosyn::cli {
namespace {

using namespace gyrosyn::synthesis;

class VerifyCommand : public Command {
 public:
  void Configure(CLI::App& sub) override {
    sub.add_option("--gains", gains_, "gains.json written by `gyrosyn synth`")->required();
    sub.add_option("--rotor", rotor_,
                   "Rotor TOML for the full-model check (default: the one named in the file)");
    sub.add_flag("--json", json_, "Print the verification as JSON on stdout");
    sub.add_flag("--strict", strict_,
                 "Exit 1 also when the LMIs fail between grid points (verdict not_certified); "
                 "by default only an unstable closed loop exits 1");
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
    const VerificationReport rep = VerifyGainTable(table, &full);
    if (json_) {
      nlohmann::json j = VerificationToJson(rep);
      j["gains"] = gains_;
      j["rotor"] = {{"path", rotor_path}, {"name", spec.name}};
      j["stored"] = {{"lmi_min_eig", table.verification.lmi_min_eig},
                     {"reduced_max_real", table.verification.reduced_max_real},
                     {"full_max_real", table.verification.full_max_real},
                     {"full_stable", table.verification.full_stable}};
      std::cout << j.dump(2) << "\n";
    } else {
      std::cout << "gyrosyn verify: " << gains_ << " (" << table.plant.method
                << " r = " << table.plant.modes_per_plane << ", " << table.states()
                << " states, γ = " << table.gamma << ") against rotor " << spec.name << "\n"
                << rep.Report();
    }
    if (strict_) return rep.passed() ? kExitOk : kExitFailed;
    return rep.stable() ? kExitOk : kExitFailed;
  }

 private:
  std::string gains_, rotor_;
  bool json_ = false;
  bool strict_ = false;
};

}  // namespace

GYROSYN_REGISTER_COMMAND("verify", "Re-run the verification checks of a gains.json file",
                         VerifyCommand);

}  // namespace gyrosyn::cli
