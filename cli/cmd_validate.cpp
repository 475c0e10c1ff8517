// slf validate: checks .slf files against spec/slf.md with the independent validator.
#include <CLI/CLI.hpp>

#include <algorithm>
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
    uint64_t max_decoded_mib = 4096;
    int threads = 0;
  };
  auto opt = std::make_shared<Options>();
  sub.add_option("files", opt->files, "The .slf files to check")->required();
  sub.add_option("--format", opt->format, "Report as text (one line per issue) or json")
      ->check(CLI::IsMember({"text", "json"}));
  sub.add_option("--max-decoded-mib", opt->max_decoded_mib,
                 "Most MiB of zstd-decoded chunk data held at once (one chunk at most half of it, "
                 "and never more than 2048); a larger chunk is reported as code 2017, not decoded")
      ->check(CLI::Range(uint64_t(1), uint64_t(1) << 30));
  sub.add_option("--threads", opt->threads,
                 "Worker threads (0: all cores, or SLF_THREADS); the report does not depend on it")
      ->check(CLI::NonNegativeNumber);
  sub.add_flag("-q,--quiet", opt->quiet, "Text format: print only the verdict line of each file");
  sub.footer(
      "Every issue has a stable code (spec/validator.md), a severity (fatal, error, warning) and a "
      "byte offset.\nExit status: 0 all files valid (warnings allowed), 3 some file invalid, "
      "2 some file could not be read, 1 usage error.");
  return [opt]() -> int {
    std::vector<validator::Report> reports;
    bool io_failure = false, invalid = false;
    validator::Limits limits;
    limits.max_memory_bytes = opt->max_decoded_mib << 20;
    limits.max_chunk_bytes = std::min(limits.max_chunk_bytes, limits.max_memory_bytes / 2);
    limits.threads = opt->threads;
    for (const std::string& path : opt->files) {
      StatusOr<validator::Report> report = validator::validate_file(path, limits);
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
