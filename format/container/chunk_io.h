// Chunk bytes to and from the file: a streaming chunk sink (CRC of the stored bytes, optional
// zstd, 8-byte padding) and the exact-size zstd decoder readers use on hostile input.
#pragma once

#include <cstdint>
#include <cstdio>
#include <memory>
#include <vector>

#include "format/container/chunks.h"
#include "format/core/file_io.h"
#include "format/core/status.h"

namespace slf::container {

class ChunkSink {
 public:
  // Starts a chunk at the file's current end (which must be 8-aligned). With zstd and a known
  // `pledged_raw_length` the frame records its content size.
  static StatusOr<std::unique_ptr<ChunkSink>> Create(AtomicFile* file, ChunkType type, bool zstd,
                                                     int level, int64_t pledged_raw_length = -1);
  ~ChunkSink();
  ChunkSink(const ChunkSink&) = delete;
  ChunkSink& operator=(const ChunkSink&) = delete;

  Status write(const void* data, size_t n);
  // Ends the current frame (framed unit data, spec/slf.md section 8.1): with zstd the stored
  // bytes so far form complete frames and the next write starts a new one. Returns the ended
  // frame's stored offset within the chunk and the CRC-32C of its stored bytes. Nothing may
  // have been written since the last end_frame() only if nothing was written at all (no empty
  // frames).
  StatusOr<UnitFrame> end_frame();
  // Ends the frame (unless end_frame() just did), writes the zero padding and returns the
  // table entry.
  StatusOr<ChunkEntry> close();

  struct Impl;

 private:
  explicit ChunkSink(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

// An anonymous temporary file that collects bytes and later replays them into a sink; keeps a
// writer's memory independent of the field's size.
class SpoolFile {
 public:
  static StatusOr<std::unique_ptr<SpoolFile>> Create();
  ~SpoolFile();
  SpoolFile(const SpoolFile&) = delete;
  SpoolFile& operator=(const SpoolFile&) = delete;
  Status write(const void* data, size_t n);
  uint64_t size() const { return size_; }
  Status replay(ChunkSink& sink);

 private:
  explicit SpoolFile(std::FILE* f) : file_(f) {}
  std::FILE* file_;
  uint64_t size_ = 0;
};

// Decodes one zstd frame into exactly `raw_length` bytes at `out`. Rejects a frame whose
// declared content size differs, that produces more or fewer bytes, or that has trailing data.
// Never allocates from sizes found in `src`.
Status zstd_decode_exact(const uint8_t* src, size_t src_size, uint8_t* out, uint64_t raw_length);

}  // namespace slf::container
