// The unit codec (paper section 3): a 128 x 128 unit image -> 3-level nonstandard Haar,
// one byte per channel, L2 thresholding, 8 x 8 significance maps with tags and offsets,
// and an optional 256-entry colour table shared by G units. See spec/codec.md.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include "format/core/status.h"
#include "slf/types.h"  // DecodeStats

namespace slf {

constexpr int kUnitSize = 128;                 // unit images are kUnitSize x kUnitSize
constexpr int kUnitPixels = kUnitSize * kUnitSize;
constexpr int kSubblockSize = 8;               // significance-map subblocks are 8 x 8
constexpr int kSubblocksPerRow = kUnitSize / kSubblockSize;     // 16
constexpr int kSubblockCount = kSubblocksPerRow * kSubblocksPerRow;  // 256
constexpr int kHaarLevels = 3;
constexpr int kColourTableEntries = 256;

// Pixels row-major, channels interleaved (RGB8 or RGBA8), row 0 at the top.
struct UnitImage {
  int channels = 3;
  std::vector<uint8_t> pixels;  // kUnitPixels * channels
};

// One coded unit, exactly the paper's structures.
struct EncodedUnit {
  uint16_t nonnull_subblocks = 0;             // 0..256; disambiguates the all-non-null case
  uint32_t coefficient_count = 0;             // entries in the stream (0..16384)
  std::array<uint8_t, kSubblockCount> tags{}; // 0 = null, else 1, 2, ... in scan order
  std::vector<uint8_t> flags;                 // 8 bytes per non-null subblock, in tag order
  std::vector<uint16_t> offsets;              // first-coefficient index per non-null subblock
  std::vector<uint8_t> stream;                // coefficient_count * (vq ? 1 : channels) bytes
};

// Shared by a group of G consecutive units when VQ is on.
struct ColourTable {
  int channels = 3;
  int entries = 0;               // used entries, 1..256 (unused ones are absent)
  std::vector<uint8_t> data;     // entries * channels bytes
  // Encoder bookkeeping, not needed to decode: entries [0, average_entries) were built for
  // LL3 averages (read as unsigned bytes), the rest for details (read as int8). A reader
  // interprets an entry by the coefficient that references it, never by this split.
  int average_entries = 0;
};

struct EncodedGroup {
  std::vector<EncodedUnit> units;
  std::optional<ColourTable> table;  // present iff VQ was on
};

struct EncodeOptions {
  int channels = 3;               // 3 (RGB8) or 4 (RGBA8)
  // Thresholding: if tau is set, details with L2 norm < tau are deleted; otherwise tau is
  // chosen so that a fraction `alpha` of all coefficients of each unit stays.
  std::optional<double> tau;
  double alpha = 0.10;
  bool vq = true;                 // false: the stream stores coefficients themselves
  uint64_t seed = 0x5EED5EEDull;  // k-means++ seeding; fixed for reproducible files
  int kmeans_iterations = 16;     // Lloyd steps after seeding, 0..1000
  int threads = 0;                // parallel_for threads (0 = default); output is identical
};

// Encodes 1..8 units that share one colour table. Deterministic for given input and options.
StatusOr<EncodedGroup> encode_group(std::span<const UnitImage> units, const EncodeOptions& options);

// A non-owning view of one coded unit (so a reader can point straight into a mapped file).
struct UnitView {
  const uint8_t* tags = nullptr;     // 256 bytes
  const uint8_t* flags = nullptr;    // 8 * nonnull_subblocks bytes
  const uint8_t* offsets = nullptr;  // 2 * nonnull_subblocks bytes, little-endian u16
  const uint8_t* stream = nullptr;
  uint16_t nonnull_subblocks = 0;
  uint32_t coefficient_count = 0;
  int channels = 3;
  const uint8_t* table = nullptr;    // colour table data when VQ; nullptr otherwise
  int table_entries = 0;
  // Bytes available at `stream` (check_unit requires coefficient_count * (table ? 1 :
  // channels) <= stream_bytes). kUnknownStreamBytes: the caller vouches for the length.
  uint64_t stream_bytes = kUnknownStreamBytes;
  static constexpr uint64_t kUnknownStreamBytes = ~uint64_t(0);
};

// `offsets_le` must outlive the view: EncodedUnit keeps u16 host-order, so callers that
// need a view of an in-memory EncodedUnit serialise offsets with serialise_offsets().
std::vector<uint8_t> serialise_offsets(const EncodedUnit& unit);
UnitView make_view(const EncodedUnit& unit, const std::vector<uint8_t>& offsets_le,
                   const ColourTable* table, int channels);

// Checks every structural invariant of a view (tags 1..n in order, offsets equal the running
// popcount, stream length, indices inside the table). Readers call it once per unit; the
// decode functions below assume a view that passed it and then never read out of bounds.
Status check_unit(const UnitView& unit);

// The LL3 averages lie in subblocks 0, 1, 16 and 17 (spec/codec.md section 1): scan positions
// below this one.
constexpr int kAverageSubblockEnd = kSubblocksPerRow + 2;  // 18

// check_unit's rules for scan positions 0 .. 17 alone (their tags, flag blocks, offsets and
// stream entries; the header fields as check_unit): what decode_block_average at coarsening 3
// (the LL3 average) reads. A unit that passes check_unit passes it; one that passes it may
// still fail check_unit, so it licenses LL3 reads only (spec/codec.md section 4). A reader
// showing a coarse frame runs it instead of the whole check, which reads all of the unit.
Status check_unit_averages(const UnitView& unit);

enum class RankMethod : uint8_t { kPopcount, kTable16 };

// Reconstructed colour of pixel (row, col) of the unit (10 coefficients, 3 levels), each
// channel clamped to [0, 255] at the end. out receives `channels` bytes. row and col are
// taken modulo 128.
void decode_pixel(const UnitView& unit, int row, int col, uint8_t* out,
                  RankMethod rank = RankMethod::kPopcount);

// Level of detail (spec/codec.md section 6): the reconstructed average of the aligned
// 2^m x 2^m block holding pixel (row, col), m = `coarsening` in 0..3 (clamped): the LL3
// average plus the details of tree levels 3 .. m + 1 (1 + 3 (3 - m) coefficients), clamped
// to [0, 255] at the end. m = 0 is decode_pixel; m = 3 reads the LL3 average alone.
void decode_block_average(const UnitView& unit, int row, int col, int coarsening, uint8_t* out,
                          RankMethod rank = RankMethod::kPopcount);

// Incremental decoding state for one directional sphere: the last root-to-leaf path.
// Level index 0, 1, 2 = tree levels 3, 2, 1. key: node id (row * side + col) of the node
// on the last path at that level, -1 = empty; value: the node's four reconstructed
// children (c1..c4 = top-left, top-right, bottom-left, bottom-right), per channel, not
// clamped. `unit` identifies the unit the path belongs to (its tags pointer): a lookup in
// another unit starts afresh. Call reset() if the memory behind a unit is reused.
struct PathCursor {
  const void* unit = nullptr;
  int32_t key[kHaarLevels] = {-1, -1, -1};
  int16_t value[kHaarLevels][4][4] = {};
  void reset() { unit = nullptr; key[0] = key[1] = key[2] = -1; }
};

void decode_pixel_incremental(const UnitView& unit, int row, int col, PathCursor& cursor,
                              uint8_t* out, RankMethod rank = RankMethod::kPopcount,
                              DecodeStats* stats = nullptr);

// Whole-unit reconstruction (kUnitPixels * channels bytes).
void decode_unit(const UnitView& unit, uint8_t* out);

// The pixels [row0, row0 + rows) x [col0, col0 + cols) of the unit, row r of the region at
// out + r * out_row_stride (bytes), each pixel `channels` bytes. Identical to decode_unit's
// pixels there. A region aligned to 8 x 8 (row0, col0, rows, cols multiples of 8) is
// reconstructed an 8 x 8 block at a time from its 64 coefficients (1 average, 3 + 12 + 48
// details), one fetch per pixel; other regions pixel by pixel (decode_pixel). The region must
// lie inside the unit.
void decode_region(const UnitView& unit, int row0, int col0, int rows, int cols, uint8_t* out,
                   size_t out_row_stride);

// The paper's alpha (coefficients kept / 16384) and beta (non-null subblocks / 256).
double unit_alpha(const EncodedUnit& unit);
double unit_beta(const EncodedUnit& unit);
// Bytes the paper counts for one unit: 16384*alpha*(vq ? 1 : channels) + 10*256*beta + 256.
uint64_t unit_coded_bytes(const EncodedUnit& unit, bool vq, int channels);
// The paper's rho for one unit (coded bytes / raw bytes, colour table excluded):
// alpha/3 + 5*beta/96 + 1/192 for RGB with VQ.
double unit_rho(const EncodedUnit& unit, bool vq, int channels);
// Coded bytes of a whole group including its colour table (entries * channels bytes).
uint64_t group_coded_bytes(const EncodedGroup& group, int channels);

// The worst-case per-channel reconstruction error of the quantised transform with every
// coefficient kept and VQ off (spec/codec.md §2): 10 coefficients, each off by <= 1/2.
constexpr int kMaxQuantisationError = 5;

}  // namespace slf
