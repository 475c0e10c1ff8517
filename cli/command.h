// How a subcommand plugs into `slf`: each cli/cmd_*.cpp registers itself with
// SLF_REGISTER_COMMAND, so adding a command touches no shared file.
#pragma once

#include <functional>
#include <string>

#include "format/core/status.h"

namespace CLI {
class App;
}

namespace slf::cli {

// Exit statuses shared by every command.
constexpr int kExitOk = 0;
constexpr int kExitUsage = 1;
constexpr int kExitIo = 2;      // input/output failure
constexpr int kExitInvalid = 3; // the input was read and found invalid

// setup() adds the command's options to `sub` and returns the function that runs it.
using CommandSetup = std::function<std::function<int()>(CLI::App& sub)>;

struct CommandSpec {
  std::string name;
  std::string summary;
  CommandSetup setup;
};

bool register_command(CommandSpec spec);

// Prints "slf <command>: <status>" to stderr and returns the exit status for it.
int report_error(const std::string& command, const Status& status);

}  // namespace slf::cli

#define SLF_REGISTER_COMMAND(ident, name, summary, setup)                     \
  namespace {                                                                 \
  [[maybe_unused]] const bool slf_registered_##ident =                        \
      ::slf::cli::register_command({name, summary, setup});                   \
  }
