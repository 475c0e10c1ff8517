// Text and JSON renderings of validation reports.
#include <nlohmann/json.hpp>

#include "validator/validator.h"

namespace slf::validator {

void write_text(std::ostream& out, const Report& report) {
  for (const Issue& i : report.issues)
    out << report.path << ": " << severity_name(i.severity) << " " << i.code << " at byte " << i.offset << ": "
        << i.message << "\n";
  if (report.suppressed) out << report.path << ": " << report.suppressed << " further issues not listed\n";
  out << report.path << ": " << (report.valid() ? "valid" : "INVALID") << "\n";
}

std::string to_json(const std::vector<Report>& reports) {
  nlohmann::json files = nlohmann::json::array();
  for (const Report& r : reports) {
    nlohmann::json issues = nlohmann::json::array();
    for (const Issue& i : r.issues) {
      const IssueKind* kind = find_issue_kind(i.code);
      issues.push_back({{"code", i.code},
                        {"name", kind ? kind->name : "unknown"},
                        {"severity", severity_name(i.severity)},
                        {"offset", i.offset},
                        {"message", i.message}});
    }
    files.push_back({{"path", r.path}, {"valid", r.valid()}, {"issues", issues}, {"suppressed", r.suppressed}});
  }
  // Replace invalid UTF-8 from paths rather than throwing.
  return nlohmann::json{{"files", files}}.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) + "\n";
}

}  // namespace slf::validator
