/* SLF_API marks what the installed shared libraries (libslf.so, libslf_validate.so) export:
 * the slf_* C functions and the slf:: C++ public API. Everything else in the project is
 * compiled with -fvisibility=hidden -fvisibility-inlines-hidden (the top CMakeLists.txt),
 * and the libraries' version scripts drop what static dependencies (Draco, zstd, the C++
 * standard library's template instantiations) would otherwise export. C and C++. */
#ifndef SLF_EXPORT_H_
#define SLF_EXPORT_H_

#if defined(_WIN32)
#define SLF_API
#elif defined(__cplusplus) && (defined(__GNUC__) || defined(__clang__))
#define SLF_API [[gnu::visibility("default")]] /* may follow [[nodiscard]] */
#elif defined(__GNUC__) || defined(__clang__)
#define SLF_API __attribute__((visibility("default")))
#else
#define SLF_API
#endif

/* SLF_DEPRECATED(msg): a name kept for one release after it was renamed. */
#if defined(__GNUC__) || defined(__clang__)
#define SLF_DEPRECATED(msg) __attribute__((deprecated(msg)))
#else
#define SLF_DEPRECATED(msg)
#endif

#endif /* SLF_EXPORT_H_ */
