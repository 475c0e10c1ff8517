// Takes a valid .slf file apart into chunks and puts it back together with the layout,
// table and header recomputed, so tests can craft files that are valid except for one thing.
#pragma once

#include <cstring>
#include <vector>

#include "format/container/chunks.h"
#include "format/core/bytes.h"
#include "format/core/checked.h"
#include "format/core/crc32c.h"

namespace slf::testing {

struct LooseChunk {
  container::ChunkEntry entry;  // offset/crc recomputed on assembly; raw_length kept as given
  std::vector<uint8_t> stored;
};

struct LooseFile {
  container::Header header;
  std::vector<LooseChunk> chunks;
};

inline LooseFile take_apart(const std::vector<uint8_t>& file) {
  LooseFile out;
  out.header = *container::parse_header(file, file.size());
  auto entries = *container::parse_chunk_table(
      std::span<const uint8_t>(file.data() + out.header.table_offset,
                               size_t(out.header.chunk_count) * container::kChunkEntrySize),
      out.header);
  for (const auto& e : entries)
    out.chunks.push_back({e, std::vector<uint8_t>(file.begin() + long(e.offset),
                                                  file.begin() + long(e.offset + e.stored_length))});
  return out;
}

inline LooseChunk* find_chunk(LooseFile& f, const container::ChunkType& t) {
  for (auto& c : f.chunks)
    if (c.entry.type == t) return &c;
  return nullptr;
}

// Lays the chunks out as spec/slf.md section 2 says; CRCs are recomputed unless keep_crc.
inline std::vector<uint8_t> assemble(LooseFile f, bool keep_crc = false) {
  std::vector<uint8_t> out(container::kHeaderSize, 0);
  for (auto& c : f.chunks) {
    c.entry.offset = out.size();
    c.entry.stored_length = c.stored.size();
    if (c.entry.coding == container::ChunkCoding::kNone) c.entry.raw_length = c.stored.size();
    if (!keep_crc) c.entry.crc = crc32c(c.stored.data(), c.stored.size());
    out.insert(out.end(), c.stored.begin(), c.stored.end());
    out.resize(align_up(out.size(), 8), 0);
  }
  f.header.table_offset = out.size();
  f.header.chunk_count = uint32_t(f.chunks.size());
  std::vector<uint8_t> table(f.chunks.size() * container::kChunkEntrySize);
  for (size_t i = 0; i < f.chunks.size(); ++i)
    container::serialise_chunk_entry(f.chunks[i].entry, &table[i * container::kChunkEntrySize]);
  f.header.table_crc = crc32c(table.data(), table.size());
  out.insert(out.end(), table.begin(), table.end());
  f.header.file_size = out.size();
  const auto h = container::serialise_header(f.header);
  std::memcpy(out.data(), h.data(), h.size());
  return out;
}

}  // namespace slf::testing
