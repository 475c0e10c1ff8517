// Errors as values: every fallible slf function returns Status or StatusOr<T>.
// No exception crosses a library boundary (the Draco convention). Public and installed
// (slf/status.h); inside the project format/core/status.h includes it.
#pragma once

#include <cassert>
#include <string>
#include <string_view>
#include <utility>
#include <variant>

#include "slf/export.h"

namespace slf {

// Stable numeric values: the C API exposes them as slf_error.
enum class ErrorCode : int {
  kOk = 0,
  kInvalidArgument = 1,  // caller passed something out of the documented domain
  kIoError = 2,          // open/read/write/rename failed at the OS level
  kFormatError = 3,      // input bytes violate the format they claim to be
  kUnsupported = 4,      // well-formed but uses a feature or version we do not implement
  kLimitExceeded = 5,    // a caller-set or built-in resource limit would be exceeded
  kOutOfRange = 6,       // index/coordinate outside the valid range
  kChecksumMismatch = 7, // CRC or other integrity check failed
  kTruncated = 8,        // input ends before a declared structure does
  kNotFound = 9,         // named item (chunk, key, file) does not exist
  kInternal = 10,        // a bug in slf; please report
};

SLF_API const char* error_code_name(ErrorCode code);

class [[nodiscard]] SLF_API Status {
 public:
  Status() = default;
  Status(ErrorCode code, std::string message) : code_(code), message_(std::move(message)) {}

  static Status Ok() { return {}; }

  bool ok() const { return code_ == ErrorCode::kOk; }
  ErrorCode code() const { return code_; }
  const std::string& message() const { return message_; }
  // "format error: file.slf: chunk 'UIDX' at offset 96: ...".
  std::string to_string() const;

  // Prefixes context ("while reading X: ") to the message; keeps the code.
  Status with_context(std::string_view context) const;

 private:
  ErrorCode code_ = ErrorCode::kOk;
  std::string message_;
};

inline Status InvalidArgument(std::string m) { return {ErrorCode::kInvalidArgument, std::move(m)}; }
inline Status IoError(std::string m) { return {ErrorCode::kIoError, std::move(m)}; }
inline Status FormatError(std::string m) { return {ErrorCode::kFormatError, std::move(m)}; }
inline Status Unsupported(std::string m) { return {ErrorCode::kUnsupported, std::move(m)}; }
inline Status LimitExceeded(std::string m) { return {ErrorCode::kLimitExceeded, std::move(m)}; }
inline Status OutOfRange(std::string m) { return {ErrorCode::kOutOfRange, std::move(m)}; }
inline Status ChecksumMismatch(std::string m) { return {ErrorCode::kChecksumMismatch, std::move(m)}; }
inline Status Truncated(std::string m) { return {ErrorCode::kTruncated, std::move(m)}; }
inline Status NotFound(std::string m) { return {ErrorCode::kNotFound, std::move(m)}; }
inline Status Internal(std::string m) { return {ErrorCode::kInternal, std::move(m)}; }

template <typename T>
class [[nodiscard]] StatusOr {
 public:
  StatusOr(T value) : v_(std::move(value)) {}  // NOLINT: implicit by design
  StatusOr(Status status) : v_(std::move(status)) {  // NOLINT
    assert(!std::get<Status>(v_).ok() && "StatusOr built from an OK status");
    if (std::get<Status>(v_).ok()) v_ = Status(ErrorCode::kInternal, "StatusOr built from OK status");
  }

  bool ok() const { return std::holds_alternative<T>(v_); }
  Status status() const { return ok() ? Status::Ok() : std::get<Status>(v_); }

  const T& value() const& { assert(ok()); return std::get<T>(v_); }
  T& value() & { assert(ok()); return std::get<T>(v_); }
  T&& value() && { assert(ok()); return std::get<T>(std::move(v_)); }
  const T& operator*() const& { return value(); }
  T& operator*() & { return value(); }
  const T* operator->() const { return &value(); }
  T* operator->() { return &value(); }

 private:
  std::variant<T, Status> v_;
};

}  // namespace slf

#define SLF_CONCAT_INNER(a, b) a##b
#define SLF_CONCAT(a, b) SLF_CONCAT_INNER(a, b)

#define SLF_RETURN_IF_ERROR(expr)                 \
  do {                                            \
    ::slf::Status slf_status_ = (expr);           \
    if (!slf_status_.ok()) return slf_status_;    \
  } while (0)

#define SLF_ASSIGN_OR_RETURN_IMPL(tmp, lhs, expr) \
  auto tmp = (expr);                              \
  if (!tmp.ok()) return tmp.status();             \
  lhs = std::move(tmp).value()

// SLF_ASSIGN_OR_RETURN(auto x, f());
#define SLF_ASSIGN_OR_RETURN(lhs, expr) \
  SLF_ASSIGN_OR_RETURN_IMPL(SLF_CONCAT(slf_statusor_, __LINE__), lhs, expr)
