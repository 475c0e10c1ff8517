// The catalogue's run-time face (the table itself is constexpr data in issue_codes.h).
#include <algorithm>

#include "validator/issue_codes.h"
#include "validator/validator.h"

namespace slf::validator {

std::span<const IssueKind> issue_catalogue() { return kIssueCatalogue; }

const IssueKind* find_issue_kind(int code) { return find_in_catalogue(code); }

const char* severity_name(Severity s) {
  switch (s) {
    case Severity::kFatal: return "fatal";
    case Severity::kError: return "error";
    case Severity::kWarning: return "warning";
  }
  return "?";
}

bool Report::valid() const {
  return std::none_of(issues.begin(), issues.end(),
                      [](const Issue& i) { return i.severity != Severity::kWarning; });
}

bool Report::has_code(int c) const {
  return std::any_of(issues.begin(), issues.end(), [c](const Issue& i) { return i.code == c; });
}

}  // namespace slf::validator
