// gyrosyn: gain-scheduled LQ controllers for flexible AMB rotors. See README.md.
#include <algorithm>
#include <exception>
#include <iostream>
#include <stdexcept>

#include "command.h"
#include "gyrosyn/model/blas_threads.h"
#include "run_record.h"

namespace gyrosyn::cli {

std::vector<CommandInfo>& CommandRegistry() {
  static std::vector<CommandInfo> registry;
  return registry;
}

bool RegisterCommand(CommandInfo info) {
  CommandRegistry().push_back(std::move(info));
  return true;
}

}  // namespace gyrosyn::cli

int main(int argc, char** argv) {
  using namespace gyrosyn::cli;
#if defined(__AVX2__) && defined(__FMA__)
  // Built for x86-64-v3 or native (CMake option GYROSYN_CPU): refuse a processor without it
  // before the first AVX instruction would kill the process with SIGILL.
  __builtin_cpu_init();
  if (!__builtin_cpu_supports("avx2") || !__builtin_cpu_supports("fma")) {
    std::cerr << "gyrosyn: this build uses AVX2 and FMA instructions, which this processor "
                 "lacks; rebuild with cmake -DGYROSYN_CPU=portable\n";
    return 2;
  }
#endif
  gyrosyn::model::UseSingleThreadedBlas();
  CLI::App app{
      "gyrosyn — gain-scheduled LQ synthesis for flexible rotors on active magnetic bearings.\n"
      "Without --rotor, every command uses the compiled-in MBC500 stand-in."};
  app.require_subcommand(1);
  app.set_version_flag("--version", "gyrosyn 0.1.0");

  auto registry = CommandRegistry();
  std::sort(registry.begin(), registry.end(),
            [](const CommandInfo& a, const CommandInfo& b) { return a.name < b.name; });
  std::vector<std::pair<CLI::App*, std::unique_ptr<Command>>> commands;
  for (const auto& info : registry) {
    CLI::App* sub = app.add_subcommand(info.name, info.description);
    auto command = info.factory();
    command->Configure(*sub);
    commands.emplace_back(sub, std::move(command));
  }

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);  // prints help or the parse error
    return code == 0 ? kExitOk : kExitUsage;
  }

  for (auto& [sub, command] : commands) {
    if (!sub->parsed()) continue;
    RunRecord record(sub->get_name(), argc, argv, OutputFolderOf(*sub));
    try {
      return record.Finish(command->Run(), "");
    } catch (const std::invalid_argument& e) {
      std::cerr << "gyrosyn " << sub->get_name() << ": error: " << e.what() << "\n";
      return record.Finish(kExitUsage, e.what());
    } catch (const std::exception& e) {
      std::cerr << "gyrosyn " << sub->get_name() << ": failed: " << e.what() << "\n";
      return record.Finish(kExitFailed, e.what());
    }
  }
  return kExitUsage;
}
