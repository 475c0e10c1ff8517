// slf info: what a file holds, or (--geometry) the tables of the two spheres.
#include <CLI/CLI.hpp>

#include <iostream>
#include <string>

#include "cli/command.h"
#include "format/geometry/geometry_report.h"

namespace slf::cli {
namespace {

std::function<int()> setup_info(CLI::App& sub) {
  struct Options {
    bool geometry = false;
    bool json = false;
  };
  auto opt = std::make_shared<Options>();
  sub.add_flag("--geometry", opt->geometry,
               "Print the directional-sphere table (levels 0-8) and positional-sphere counts");
  sub.add_flag("--json", opt->json, "Write JSON instead of text");
  return [opt]() -> int {
    if (opt->geometry) {
      write_geometry_report(std::cout, opt->json);
      return kExitOk;
    }
    std::cerr << "slf info: give --geometry\n";
    return kExitUsage;
  };
}

}  // namespace
}  // namespace slf::cli

SLF_REGISTER_COMMAND(info, "info", "Describe a .slf file, or print the sphere geometry tables",
                     slf::cli::setup_info)
