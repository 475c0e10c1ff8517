// File I/O used by every writer and parser: atomic output, pread-style and mapped input.
// Errors name the file and the OS reason.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "format/core/status.h"

namespace slf {

// Writes to "<path>.tmp-XXXXXX" beside the target; commit() flushes, fsyncs and renames it
// into place. Destroyed without commit(), it deletes the temporary: an interrupted write
// never leaves a file at `path`.
class AtomicFile {
 public:
  static StatusOr<std::unique_ptr<AtomicFile>> Create(const std::string& path);
  ~AtomicFile();
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  Status write(const void* data, size_t n);
  // Overwrites bytes already written (e.g. a header patched at the end).
  Status pwrite(const void* data, size_t n, uint64_t offset);
  uint64_t size() const { return size_; }
  Status commit();
  const std::string& path() const { return path_; }

 private:
  AtomicFile(std::string path, std::string tmp, int fd) : path_(std::move(path)), tmp_(std::move(tmp)), fd_(fd) {}
  std::string path_, tmp_;
  int fd_ = -1;
  uint64_t size_ = 0;
  bool committed_ = false;
  int slot_ = -1;  // in the table remove_temporaries_on_signals() cleans up
};

// Makes SIGINT, SIGTERM and SIGHUP delete every AtomicFile temporary still open, then end
// the process by that signal as before (so the exit status says which). For programs (the
// `slf` tool), not libraries: it replaces those signals' handlers.
void remove_temporaries_on_signals();

// Read-only random access: pread on a descriptor, or a private read-only mapping.
class RandomAccessFile {
 public:
  enum class Mode { kPread, kMmap };
  static StatusOr<std::unique_ptr<RandomAccessFile>> Open(const std::string& path, Mode mode);
  ~RandomAccessFile();
  RandomAccessFile(const RandomAccessFile&) = delete;
  RandomAccessFile& operator=(const RandomAccessFile&) = delete;

  uint64_t size() const { return size_; }
  Mode mode() const { return mode_; }
  const std::string& path() const { return path_; }
  // Reads exactly n bytes at offset, or fails (kTruncated past the end). Thread-safe.
  Status read(uint64_t offset, size_t n, void* out) const;
  // The whole file when mapped; nullptr in pread mode.
  const uint8_t* mapped() const { return map_; }

 private:
  RandomAccessFile() = default;
  std::string path_;
  Mode mode_ = Mode::kPread;
  int fd_ = -1;
  uint64_t size_ = 0;
  const uint8_t* map_ = nullptr;
};

// Reads a whole file, refusing files larger than max_bytes before allocating.
StatusOr<std::vector<uint8_t>> read_file(const std::string& path, uint64_t max_bytes);
// Writes a whole file atomically.
Status write_file_atomic(const std::string& path, const void* data, size_t n);

}  // namespace slf
