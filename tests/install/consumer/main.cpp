// Smallest use of the gyrosyn libraries: assemble the default rotor, reduce it, design and verify
// a gain-scheduled controller; also read a shipped rotor file from the installed package.
#include <iostream>

#include "gyrosyn/model/rotor.h"
#include "gyrosyn/synthesis/design.h"

int main() {
  using namespace gyrosyn;
  const model::RotorModel rotor = model::AssembleRotor(model::DefaultRotorSpec());
  std::cout << "first flexible mode " << rotor.free_free(2) << " rad/s\n";
  synthesis::DesignSettings settings;
  settings.synthesis.solver = "fast";
  settings.synthesis.grid_points = 5;
  const synthesis::DesignOutcome out = synthesis::DesignController(rotor, settings);
  if (!out.ok()) std::cerr << out.status.ToString() << "\n";
  std::cout << "gamma " << out.table.gamma << " verdict " << out.verification.verdict() << "\n";
  const model::RotorSpec heavy = model::LoadRotorSpec(ROTORS_DIR "/mbc500_heavy.toml");
  std::cout << "shipped rotor " << heavy.name << "\n";
  return out.ok() ? 0 : 1;
}
