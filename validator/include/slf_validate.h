/* The slf validator's C API (spec/validator.md): checks a file against spec/slf.md with the
 * independent byte-level checker behind `slf validate`, for bindings (Python's slf.validate)
 * and tools that cannot link C++. Library libslf_validate.so; it does not need libslf.so. */
#ifndef SLF_VALIDATE_H_
#define SLF_VALIDATE_H_

#include "slf/export.h" /* SLF_API: what the shared library exports */

#ifdef __cplusplus
extern "C" {
#endif

/* Checks the file at `path`. On success (return 0) *json receives, as a NUL-terminated string
 * the caller frees with slf_validate_free, the report `slf validate --json` prints:
 * {"files": [{"path", "valid", "issues": [{"code", "name", "severity", "offset", "message"}],
 * "suppressed"}]}. An invalid file is a successful check with issues; only input/output
 * failures (and a NULL argument) return non-zero: the slf_error code (slf.h), with
 * slf_validate_last_error_message() describing it and *json NULL. */
SLF_API int slf_validate_json(const char* path, char** json);
SLF_API void slf_validate_free(char* json);
/* The message of the last failed call on this thread ("" if none). */
SLF_API const char* slf_validate_last_error_message(void);

#ifdef __cplusplus
}
#endif

#endif /* SLF_VALIDATE_H_ */
