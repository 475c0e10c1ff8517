// The independent .slf checker behind `slf validate`: its own byte-level read path over
// spec/slf.md (it does not use the reader or the container parser it is meant to check),
// reporting every violation with a stable numeric code (spec/validator.md).
#pragma once

#include <cstdint>
#include <ostream>
#include <span>
#include <string>
#include <vector>

#include "format/core/limits.h"
#include "format/core/status.h"

namespace slf::validator {

enum class Severity : uint8_t {
  kFatal = 0,    // checking cannot go on past this point
  kError = 1,    // the file breaks a MUST rule; checking goes on
  kWarning = 2,  // allowed, but worth knowing (the file stays valid)
};
const char* severity_name(Severity s);

struct Issue {
  int code = 0;
  Severity severity = Severity::kError;
  uint64_t offset = 0;  // byte offset in the file of the field at fault
  std::string message;  // names the field
};

// One entry of the catalogue of codes (spec/validator.md lists the same table).
struct IssueKind {
  int code;
  Severity severity;
  const char* name;     // short identifier, e.g. "header_crc"
  const char* summary;  // one line: what is wrong
};
std::span<const IssueKind> issue_catalogue();
const IssueKind* find_issue_kind(int code);

// What a hostile file may make the validator spend (spec/validator.md, "Limits"): the
// reader's limits (format/core/limits.h), so that one slf::Limits value bounds both
// (validator::Limits{reader_limits}). The validator reads them as: max_chunk_bytes, the
// raw_length of one zstd chunk it decodes; max_memory_bytes, all decoded chunk bytes it holds
// at once (the file itself is held once, read or mapped, so uncompressed chunks cost nothing
// more); the counts as the reader does. max_chunks it does not apply: it checks any table the
// format allows (65536 entries, each in 40 bytes of the file), since a table beyond the
// reader's max_chunks is valid.
struct Limits : slf::Limits {
  size_t max_issues_per_code = 16;  // further occurrences are counted, not listed

  // How checking runs (not limits of the file; the report does not depend on them):
  int threads = 0;                             // 0: resolve_thread_count() (SLF_THREADS, cores)
  uint64_t unit_block_bytes = uint64_t(1) << 20;  // zstd unit data is decoded through 4 blocks
                                                  // of this (at least the largest unit, 68,352)
};

struct Report {
  std::string path;
  std::vector<Issue> issues;
  uint64_t suppressed = 0;  // occurrences beyond max_issues_per_code
  // No fatal issue and no error.
  bool valid() const;
  bool has_code(int code) const;
};

// Checks a whole file held in memory.
Report validate_bytes(std::span<const uint8_t> bytes, const Limits& limits = {},
                      std::string path = "<memory>");
// Reads the file into memory (up to 1 GiB; a larger one is mapped) and checks it; a Status
// only for input/output failures.
StatusOr<Report> validate_file(const std::string& path, const Limits& limits = {});

void write_text(std::ostream& out, const Report& report);
// One JSON object per report: {"path", "valid", "issues": [{code, severity, offset, message}]}.
std::string to_json(const std::vector<Report>& reports);

}  // namespace slf::validator
