// The crafted-file corpus of the validator tests (the pattern of Khronos' KTX conformance
// suite): small valid files made by the real writer, then one defect per issue code, applied
// at the level where it is meant to sit (chunk contents are re-laid out with fresh CRCs, so
// that a deep defect is not masked by a checksum; header and table defects patch bytes and
// fix the CRCs above them).
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <set>
#include <string>
#include <vector>

#include "format/core/status.h"
#include "validator/validator.h"

namespace slf::corpus {

using Bytes = std::vector<uint8_t>;

struct BaseOptions {
  bool vq = true;
  bool draco_mesh = false;  // PMSH (and prxy) as Draco (else raw)
  bool zstd_units = false;  // UDAT through zstd
  bool proxy = false;       // with a depth proxy: a bipyramid of 5 vertices and 6 triangles
  bool zstd_proxy = false;  // prxy through zstd
  uint32_t unit_frame_units = 0;  // framed unit data (format 1.1, UFRM) of this many units
  bool omit_mesh = false;   // no PMSH: required feature bit 1, version 1.1
  int positional_level = 0;  // octahedron level: 4^L * 4 + 2 vertices (level 4: 1,026, 513 units)
};
// A small valid file (octahedron level 0, directional level 5: 6 vertices, 3 units, 2 groups),
// written by FieldWriter into a temporary folder and read back. A few KB.
StatusOr<Bytes> make_base_file(const BaseOptions& options = {});

// An .slf file as a list of chunks, for re-laying out edited contents.
struct RawChunk {
  std::array<char, 4> type{};
  uint8_t coding = 0;
  Bytes stored;
  uint64_t raw_length = 0;
  uint64_t gap_before = 0;     // extra zero bytes before the chunk (a layout defect)
  uint8_t padding_byte = 0;    // value of the padding after it (non-zero: a defect)
};
struct RawFile {
  uint16_t version_minor = 0;
  uint64_t required_features = 0;
  std::vector<RawChunk> chunks;
  RawChunk* find(const char* type);
  Bytes& content(const char* type);  // stored bytes of an uncompressed chunk
};
// Splits a trusted (writer-made) file into its chunks.
RawFile split(const Bytes& file);
// Lays the chunks out as section 2 says, with CRCs, table and header.
Bytes build(const RawFile& file);

// Re-computes table_crc and header_crc after a patch of the table or header.
void fix_table_crc(Bytes& file);
void fix_header_crc(Bytes& file);
// Offset of table entry i.
uint64_t entry_offset(const Bytes& file, uint32_t i);
int find_entry(const Bytes& file, const char* type);

struct Case {
  int code;              // the code the file is made for
  std::string name;      // file stem: "<code>_<what>"
  std::set<int> expect;  // exactly the codes the validator must report (includes `code`)
  Bytes bytes;
  validator::Limits limits;
};
// One case per code of the catalogue at least.
StatusOr<std::vector<Case>> make_corpus();

}  // namespace slf::corpus
