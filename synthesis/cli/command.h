// Subcommand registry of the `gyrosyn` executable. Each subcommand lives in its own
// cli/command_<name>.cpp and registers itself with GYROSYN_REGISTER_COMMAND.
//
// Exit codes (docs/cli.md#exit-codes-and-errors): 0 success; 1 computation failed; 2 bad input or
// usage. Run() may throw: std::invalid_argument → exit 2 (message must name file, key and rule);
// any other std::exception → exit 1. Or it returns the exit code itself.
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

namespace gyrosyn::cli {

class Command {
 public:
  virtual ~Command() = default;
  /// Adds this command's options to its subcommand `sub` (already named and described).
  virtual void Configure(CLI::App& sub) = 0;
  /// Runs after a successful parse; returns the exit code.
  virtual int Run() = 0;
};

struct CommandInfo {
  std::string name;
  std::string description;
  std::function<std::unique_ptr<Command>()> factory;
};

/// Registered commands, in registration order (sorted by name when listed).
std::vector<CommandInfo>& CommandRegistry();
bool RegisterCommand(CommandInfo info);

/// Exit codes.
inline constexpr int kExitOk = 0;
inline constexpr int kExitFailed = 1;
inline constexpr int kExitUsage = 2;

}  // namespace gyrosyn::cli

#define GYROSYN_CONCAT_INNER(a, b) a##b
#define GYROSYN_CONCAT(a, b) GYROSYN_CONCAT_INNER(a, b)
/// GYROSYN_REGISTER_COMMAND("model", "Assemble the rotor model", ModelCommand);
#define GYROSYN_REGISTER_COMMAND(NAME, DESCRIPTION, TYPE)           \
  static const bool GYROSYN_CONCAT(gyrosyn_registered_, __LINE__) = \
      ::gyrosyn::cli::RegisterCommand(                              \
          {NAME, DESCRIPTION,                                       \
           [] { return std::unique_ptr<::gyrosyn::cli::Command>(new TYPE()); }})
