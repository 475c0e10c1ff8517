// The validator's C API: validate_file and to_json behind a C signature; no exception or C++
// type crosses it.
#include "slf_validate.h"

#include <cstdlib>
#include <cstring>
#include <new>
#include <string>

#include "validator/validator.h"

namespace {
thread_local std::string g_last_error;

int fail(int code, std::string message) {
  g_last_error = std::move(message);
  return code;
}
}  // namespace

extern "C" {

int slf_validate_json(const char* path, char** json) {
  constexpr int kInvalidArgument = int(slf::ErrorCode::kInvalidArgument);
  if (!json) return fail(kInvalidArgument, "slf_validate_json: json is NULL");
  *json = nullptr;
  if (!path) return fail(kInvalidArgument, "slf_validate_json: path is NULL");
  try {
    auto report = slf::validator::validate_file(path);
    if (!report.ok()) return fail(int(report.status().code()), report.status().to_string());
    const std::string text = slf::validator::to_json({*report});
    char* out = static_cast<char*>(std::malloc(text.size() + 1));
    if (!out) return fail(int(slf::ErrorCode::kLimitExceeded), "out of memory");
    std::memcpy(out, text.c_str(), text.size() + 1);
    *json = out;
    return 0;
  } catch (const std::bad_alloc&) {
    return fail(int(slf::ErrorCode::kLimitExceeded), "out of memory");
  } catch (...) {
    return fail(int(slf::ErrorCode::kInternal), "unexpected exception inside the slf validator");
  }
}

void slf_validate_free(char* json) { std::free(json); }

const char* slf_validate_last_error_message(void) { return g_last_error.c_str(); }

}  // extern "C"
