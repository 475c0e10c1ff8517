// slf validate: checks .slf files against spec/slf.md with the independent validator.
#include <CLI/CLI.hpp>

#include <iostream>
#include <string>
#include <vector>

#include "cli/command.h"
#include "validator/validator.h"

namespace slf::cli {
namespace {

std::function<int()> setup_validate(CLI::App& sub) {
  struct Options {
    std::vector<std::string> files;
    std::string format = "text";
    bool quiet = false;
  };
  auto opt = std::make_shared<Options>();
  sub.add_option("files", opt->files, "The .slf files to check")->required();
  sub.add_option("--format", opt->format, "Report as text (one line per issue) or json")
      ->check(CLI::IsMember({"text", "json"}));
  sub.add_flag("-q,--quiet", opt->quiet, "Text format: print only the verdict line of each file");
  sub.footer(
      "Every issue has a stable code (spec/validator.md), a severity (fatal, error, warning) and a "
      "byte offset.\nExit status: 0 all files valid (warnings allowed), 3 some file invalid, "
      "2 some file could not be read, 1 usage error.");
  return [opt]() -> int {
    std::vector<validator::Report> reports;
    bool io_failure = false, invalid = false;
    for (const std::string& path : opt->files) {
      StatusOr<validator::Report> report = validator::validate_file(path);
      if (!report.ok()) {
        report_error("validate", report.status());
        io_failure = true;
        continue;
      }
      invalid = invalid || !report->valid();
      if (opt->format == "text") {
        if (opt->quiet)
          std::cout << path << ": " << (report->valid() ? "valid" : "INVALID") << "\n";
        else
          validator::write_text(std::cout, *report);
      }
      reports.push_back(std::move(report).value());
    }
    if (opt->format == "json") std::cout << validator::to_json(reports);
    if (io_failure) return kExitIo;
    return invalid ? kExitInvalid : kExitOk;
  };
}

}  // namespace
}  // namespace slf::cli

SLF_REGISTER_COMMAND(validate, "validate", "Check .slf files against the format specification",
                     slf::cli::setup_validate)
