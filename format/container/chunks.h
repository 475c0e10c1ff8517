// Byte layout of the .slf container (spec/slf.md): header, chunk table, and the fixed-layout
// chunks. Shared by the writer and the reader; every parser treats its input as hostile.
#pragma once

#include <array>
#include <cstdint>
#include <map>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "format/container/field_description.h"
#include "format/core/limits.h"
#include "format/core/status.h"

namespace slf::container {

inline constexpr std::array<uint8_t, 8> kSignature = {0x89, 'S', 'L', 'F', 0x0D, 0x0A, 0x1A, 0x0A};
constexpr uint16_t kVersionMajor = 1;
// The minor version a writer writes is the smallest whose features the file uses: 0, or 1
// with a feature bit of 1.1 (spec/slf.md sections 3 and 12).
constexpr uint16_t kVersionMinor = 0;
constexpr uint16_t kVersionMinorGeneratedMeshOmitted = 1;
constexpr uint64_t kHeaderSize = 64;
constexpr uint64_t kChunkEntrySize = 40;
constexpr uint64_t kFieldDescriptionSize = 256;
constexpr uint64_t kUnitRecordSize = 16;
constexpr uint64_t kMeshHeaderSize = 24;
constexpr uint32_t kMaxChunkCount = 65536;
// Required-feature bit 0 (version 1.1): UDAT is stored as independent frames indexed by UFRM
// (spec/slf.md section 8.1), so one group of units decodes alone.
constexpr uint64_t kFeatureFramedUnits = 1;
constexpr uint16_t kVersionMinorFramedUnits = 1;  // the minor version that defines it
constexpr uint64_t kUnitFramesHeadSize = 8;
constexpr uint64_t kUnitFrameRecordSize = 16;
// Required-feature bit 1 (version 1.1): a generated positional mesh (kind 0) is not stored;
// there is no PMSH chunk and readers regenerate the mesh from FDSC's base and level.
constexpr uint64_t kFeatureGeneratedMeshOmitted = 2;
constexpr uint64_t kKnownRequiredFeatures = kFeatureFramedUnits | kFeatureGeneratedMeshOmitted;

using ChunkType = std::array<char, 4>;
inline constexpr ChunkType kUnitData = {'U', 'D', 'A', 'T'};
inline constexpr ChunkType kUnitIndex = {'U', 'I', 'D', 'X'};
inline constexpr ChunkType kColourTables = {'C', 'T', 'A', 'B'};
inline constexpr ChunkType kPositionalMesh = {'P', 'M', 'S', 'H'};
inline constexpr ChunkType kFieldDesc = {'F', 'D', 'S', 'C'};
inline constexpr ChunkType kMetadata = {'m', 'e', 't', 'a'};
inline constexpr ChunkType kProxy = {'p', 'r', 'x', 'y'};
inline constexpr ChunkType kUnitFrames = {'U', 'F', 'R', 'M'};

inline bool is_critical(const ChunkType& t) { return (uint8_t(t[0]) & 0x20) == 0; }
inline std::string type_name(const ChunkType& t) { return std::string(t.data(), 4); }
bool is_known_type(const ChunkType& t);

enum class ChunkCoding : uint8_t { kNone = 0, kZstd = 1 };
const char* coding_name(ChunkCoding c);

struct Header {
  uint16_t version_major = kVersionMajor;
  uint16_t version_minor = kVersionMinor;
  uint64_t required_features = 0;
  uint64_t compatible_features = 0;
  uint64_t file_size = 0;
  uint64_t table_offset = 0;
  uint32_t chunk_count = 0;
  uint32_t table_crc = 0;
};

struct ChunkEntry {
  ChunkType type{};
  ChunkCoding coding = ChunkCoding::kNone;
  uint32_t crc = 0;
  uint64_t offset = 0;
  uint64_t stored_length = 0;
  uint64_t raw_length = 0;
};

std::array<uint8_t, kHeaderSize> serialise_header(const Header& header);
// `bytes` is the file's first min(size, 64) bytes; `file_size` its real length. Checks in the
// order of spec/slf.md section 3, each failure with its own code and message.
StatusOr<Header> parse_header(std::span<const uint8_t> bytes, uint64_t file_size);

void serialise_chunk_entry(const ChunkEntry& entry, uint8_t* out);
// Parses and checks the table (layout of section 2, codings, CRC, duplicate critical types
// and a second meta or prxy).
// Unknown critical types are kUnsupported; unknown ancillary ones are kept (callers skip them).
StatusOr<std::vector<ChunkEntry>> parse_chunk_table(std::span<const uint8_t> table,
                                                    const Header& header);

std::array<uint8_t, kFieldDescriptionSize> serialise_field_description(const FieldDescription& d);
// Checks every rule of section 5.1 (not the stated figures, which need the unit index).
StatusOr<FieldDescription> parse_field_description(std::span<const uint8_t> bytes,
                                                   uint16_t version_minor);

struct UnitRecord {
  uint64_t data_offset = 0;
  uint32_t coefficient_count = 0;
  uint16_t nonnull_subblocks = 0;
};
void serialise_unit_record(const UnitRecord& r, uint8_t* out);
UnitRecord load_unit_record(const uint8_t* p);
// Bytes of one unit's payload in UDAT (256 + 10 n_s + n_c b).
inline uint64_t unit_payload_length(uint32_t coefficient_count, uint16_t nonnull, bool vq,
                                    int channels) {
  return 256 + 10 * uint64_t(nonnull) + uint64_t(coefficient_count) * (vq ? 1 : channels);
}
inline uint64_t colour_table_stride(int channels) { return 4 + 256 * uint64_t(channels); }

// Metadata chunk (section 10). Keys and values are checked by validate_metadata_entry; the
// count against limits.max_metadata_entries.
Status validate_metadata_entry(std::string_view key, std::string_view value);
std::vector<uint8_t> serialise_metadata(const std::map<std::string, std::string>& entries);
StatusOr<std::vector<std::pair<std::string, std::string>>> parse_metadata(
    std::span<const uint8_t> bytes, const Limits& limits);

bool is_valid_utf8(std::string_view s);

// UFRM, the frame index of framed unit data (spec/slf.md section 8.1). Frame f holds units
// [f * units_per_frame, min(U, (f + 1) * units_per_frame)); its stored bytes start at
// stored_offset inside UDAT's stored bytes and end where the next frame's start (the last at
// UDAT's stored_length).
struct UnitFrame {
  uint64_t stored_offset = 0;
  uint32_t crc = 0;  // CRC-32C of the frame's stored bytes
};
struct UnitFrames {
  uint32_t units_per_frame = 0;
  std::vector<UnitFrame> frames;
  uint64_t frame_count() const { return frames.size(); }
  uint64_t first_unit(uint64_t f) const { return f * units_per_frame; }
  uint64_t stored_end(uint64_t f, uint64_t udat_stored_length) const {
    return f + 1 < frames.size() ? frames[size_t(f + 1)].stored_offset : udat_stored_length;
  }
};
std::vector<uint8_t> serialise_unit_frames(const UnitFrames& frames);
// Checks the chunk against the field's unit count and UDAT's stored length: raw_length, a
// units_per_frame of 1..U, reserved zeros, offsets from 0 strictly increasing below
// stored_length. Allocates only after raw_length is checked.
StatusOr<UnitFrames> parse_unit_frames(std::span<const uint8_t> bytes, uint64_t unit_count,
                                       uint64_t udat_stored_length);

}  // namespace slf::container
