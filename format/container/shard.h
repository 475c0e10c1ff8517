// The shard file (spec/slf.md section 15): one part of a sharded conversion (`slf convert
// --shard k/N`), the encoded groups of a range and what `slf merge` needs to write the one-pass
// .slf file from all N parts. Not a .slf file: an interchange format between the two commands,
// read only by this module.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "format/codec/unit_codec.h"
#include "format/container/field_description.h"
#include "format/container/field_writer.h"
#include "format/core/file_io.h"
#include "format/core/status.h"

namespace slf::shard {

// "SLFSHRD" and the layout's version, 3: the writer options carry unit_frame_units.
inline constexpr std::array<char, 8> kMagic = {'S', 'L', 'F', 'S', 'H', 'R', 'D', '3'};
constexpr uint64_t kMagicSize = 8;

// Every record after the magic: u64 payload length, u32 CRC-32C of the payload, payload.
constexpr uint64_t kRecordLengthOffset = 0;
constexpr uint64_t kRecordCrcOffset = 8;
constexpr uint64_t kRecordHeadSize = 12;
// Checked before a payload is allocated. The proxy record holds a given proxy mesh.
constexpr uint64_t kMaxRecordBytes = uint64_t(64) << 20;
constexpr uint64_t kMaxProxyRecordBytes = uint64_t(1) << 30;
constexpr uint64_t kHeaderRecordOffset = kMagicSize;  // the first record

// The header record's payload. [0, kConversionSize) and [kMetadataCountOffset, end) must be
// byte-equal in all shards of one conversion; [kShardIndexOffset, kMetadataCountOffset) names
// the shard.
constexpr size_t kDescriptionOffset = 0;  // 11 u8, vertex count u64, centre 3 f64, radius f64, transform 16 f64
constexpr size_t kDescriptionBytes = 11;
constexpr size_t kDescriptionSize = kDescriptionBytes + 8 + 3 * 8 + 8 + 16 * 8;
constexpr size_t kHasTauOffset = kDescriptionOffset + kDescriptionSize;
constexpr size_t kTauOffset = kHasTauOffset + 1;
constexpr size_t kAlphaOffset = kTauOffset + 8;
constexpr size_t kSourceFingerprintOffset = kAlphaOffset + 8;
// Six (u8 zstd, i32 level): units, index, tables, mesh, metadata, proxy.
constexpr size_t kCompressionOffset = kSourceFingerprintOffset + 4;
constexpr size_t kCompressionEntrySize = 5;
constexpr size_t kCompressionCount = 6;
// Low 7 bits the MeshEncoding; bit 7 set: the generated mesh is left out.
constexpr size_t kMeshEncodingOffset = kCompressionOffset + kCompressionCount * kCompressionEntrySize;
constexpr uint8_t kMeshOmittedBit = 0x80;
constexpr size_t kUnitFrameUnitsOffset = kMeshEncodingOffset + 1;
constexpr size_t kConversionSize = kUnitFrameUnitsOffset + 4;
constexpr size_t kShardIndexOffset = kConversionSize;
constexpr size_t kShardCountOffset = kShardIndexOffset + 4;
constexpr size_t kGroupCountOffset = kShardCountOffset + 4;
constexpr size_t kFirstGroupOffset = kGroupCountOffset + 8;
constexpr size_t kEndGroupOffset = kFirstGroupOffset + 8;
// Then u32 count and per entry (u32 length, key bytes, u32 length, value bytes).
constexpr size_t kMetadataCountOffset = kEndGroupOffset + 8;
constexpr size_t kHeaderFixedSize = kMetadataCountOffset + 4;
static_assert(kConversionSize == 235 && kHeaderFixedSize == 271, "the shard header layout of SLFSHRD3");

constexpr uint32_t kMaxCoverageParts = 1u << 16;

struct Header {
  FieldDescription description;  // the caller-set part (the stated figures are the writer's)
  std::optional<double> tau;
  double alpha = 0;
  uint32_t source_fingerprint = 0;  // of the source's part names
  WriterOptions writer;
  uint32_t shard_index = 0, shard_count = 1;
  uint64_t group_count = 0, first_group = 0, end_group = 0;
  std::vector<std::pair<std::string, std::string>> metadata;
};

// The last record: rays counted, rays covered, and per source part its name and covered rays.
struct Coverage {
  uint64_t rays = 0, covered = 0;
  std::vector<std::string> part_names;
  std::vector<uint64_t> part_covered;
};

// Groups [⌊k·G/N⌋, ⌊(k+1)·G/N⌋) of G for shard k of N.
uint64_t first_group_of(uint64_t groups, uint32_t index, uint32_t count);

std::vector<uint8_t> encode_header(const Header& h);
// `where` names the record in errors ("'F': header record"); `file_offset`, its payload's
// offset in the file, makes the offsets in errors file offsets.
StatusOr<Header> decode_header(const std::vector<uint8_t>& payload, const std::string& where, uint64_t file_offset);
// Whether two header payloads describe one conversion (equal but for the shard's name).
bool same_conversion(const std::vector<uint8_t>& a, const std::vector<uint8_t>& b);

std::vector<uint8_t> encode_group(const EncodedGroup& g);
StatusOr<EncodedGroup> decode_group(const std::vector<uint8_t>& payload, const std::string& where);
std::vector<uint8_t> encode_coverage(const Coverage& c);
StatusOr<Coverage> decode_coverage(const std::vector<uint8_t>& payload, const std::string& where);

// Writes magic, header and proxy record at Create, groups as they come, the coverage record
// and commits (atomically: a failed conversion leaves no shard) at finish.
class Writer {
 public:
  static StatusOr<std::unique_ptr<Writer>> Create(const std::string& path, const Header& header,
                                                  const std::vector<uint8_t>& proxy_chunk);
  Status add_group(const EncodedGroup& g);
  Status finish(const Coverage& coverage);

 private:
  Writer() = default;
  Status write_record(const std::vector<uint8_t>& payload);
  std::unique_ptr<AtomicFile> file_;
};

// Opens a shard and reads its header and proxy record; groups and coverage follow in order.
class Reader {
 public:
  static StatusOr<Reader> Open(const std::string& path);
  const Header& header() const { return header_; }
  const std::vector<uint8_t>& header_bytes() const { return header_bytes_; }
  // The prxy chunk's content, or empty.
  const std::vector<uint8_t>& proxy_chunk() const { return proxy_; }
  std::vector<uint8_t> take_proxy_chunk() { return std::move(proxy_); }
  // Group g of [first_group, end_group), the next in the file.
  StatusOr<EncodedGroup> next_group(uint64_t g);
  // After the last group; fails unless the file ends with it.
  StatusOr<Coverage> coverage();
  const std::string& path() const { return path_; }

 private:
  Reader() = default;
  StatusOr<std::vector<uint8_t>> record(const char* what, uint64_t max_bytes);
  std::string path_;
  std::shared_ptr<RandomAccessFile> file_;
  uint64_t pos_ = 0;
  Header header_;
  std::vector<uint8_t> header_bytes_, proxy_;
};

}  // namespace slf::shard
