// `slf <command>`: the one command-line tool, in the style of git and ktx.
#include <CLI/CLI.hpp>

#include <algorithm>
#include <cstdio>
#include <iostream>
#include <memory>
#include <new>
#include <sstream>
#include <vector>

#include "cli/command.h"
#include "format/core/file_io.h"

namespace slf::cli {
namespace {

std::vector<CommandSpec>& registry() {
  static std::vector<CommandSpec> commands;
  return commands;
}

// `slf --help` lists each command with the first sentence of its description, as git does;
// `slf <command> --help` shows the whole text.
class ListFormatter : public CLI::Formatter {
 public:
  std::string make_subcommand(const CLI::App* sub) const override {
    std::string summary = sub->get_description();
    if (auto end = summary.find(". "); end != std::string::npos) summary.resize(end);
    std::stringstream out;
    CLI::detail::format_help(out, sub->get_display_name(), summary, column_width_);
    return out.str();
  }
};

}  // namespace

bool register_command(CommandSpec spec) {
  registry().push_back(std::move(spec));
  return true;
}

int report_error(const std::string& command, const Status& status) {
  std::fprintf(stderr, "slf %s: %s\n", command.c_str(), status.to_string().c_str());
  switch (status.code()) {
    case ErrorCode::kIoError:
    case ErrorCode::kNotFound:
      return kExitIo;
    case ErrorCode::kInvalidArgument:
      return kExitUsage;
    default:
      return kExitInvalid;
  }
}

}  // namespace slf::cli

int main(int argc, char** argv) {
  using namespace slf::cli;
  CLI::App app{"slf: convert, store, validate, read and view spherical light fields "
               "(Ihm, Park, Lee 1997).\nRun 'slf <command> --help' for a command's options."};
  app.name("slf");
  app.require_subcommand(1);
  app.formatter(std::make_shared<ListFormatter>());
  app.set_version_flag("--version", std::string("slf 1.0.0 (format 1.0)"));

  auto commands = registry();
  std::sort(commands.begin(), commands.end(),
            [](const CommandSpec& a, const CommandSpec& b) { return a.name < b.name; });
  std::vector<std::pair<CLI::App*, std::function<int()>>> runners;
  for (auto& spec : commands) {
    CLI::App* sub = app.add_subcommand(spec.name, spec.summary);
    runners.emplace_back(sub, spec.setup(*sub));
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    int rc = app.exit(e);
    return rc == 0 ? kExitOk : kExitUsage;
  }
  // An interrupted command leaves no "<output>.tmp-XXXXXX" behind.
  slf::remove_temporaries_on_signals();
  for (auto& [sub, run] : runners) {
    if (!sub->parsed()) continue;
    // Commands check the memory a job needs before they start (format/core/memory.h); this
    // is the backstop for what no check foresaw: a message and an exit status, not an abort.
    try {
      return run();
    } catch (const std::bad_alloc&) {
      return report_error(sub->get_name(), slf::LimitExceeded("out of memory (std::bad_alloc)"));
    }
  }
  return kExitUsage;
}
