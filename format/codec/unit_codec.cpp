#include "format/codec/unit_codec.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <string>

#include "format/codec/haar.h"
#include "format/codec/vq.h"
#include "format/core/bits.h"
#include "format/core/bytes.h"
#include "format/core/parallel.h"

namespace slf {
namespace {

using codec::coefficient_level;
using codec::coefficient_weight;

constexpr int kAverageSide = kUnitSize >> kHaarLevels;  // 16: LL3 is 16 x 16
constexpr int kAverageCount = kAverageSide * kAverageSide;

// ---------------------------------------------------------------------------------------
// Encoding

// One unit after transform, thresholding and significance mapping; its stream is filled
// in once the group's colour table (if any) is known.
struct StagedUnit {
  std::vector<int16_t> coeffs;       // Mallat layout, kUnitPixels * channels
  std::vector<uint16_t> positions;   // row * 128 + col of each stream entry, stream order
  EncodedUnit unit;
};

Status validate_options(std::span<const UnitImage> units, const EncodeOptions& o) {
  if (units.empty() || units.size() > 8)
    return InvalidArgument("encode_group: a group holds 1..8 units, got " +
                           std::to_string(units.size()));
  if (o.channels != 3 && o.channels != 4)
    return InvalidArgument("encode_group: channels must be 3 or 4, got " +
                           std::to_string(o.channels));
  if (o.tau && !(std::isfinite(*o.tau) && *o.tau >= 0))
    return InvalidArgument("encode_group: tau must be a finite number >= 0");
  if (!o.tau && !(o.alpha >= 0 && o.alpha <= 1))
    return InvalidArgument("encode_group: alpha must lie in [0, 1]");
  if (o.kmeans_iterations < 0 || o.kmeans_iterations > 1000)
    return InvalidArgument("encode_group: kmeans_iterations must lie in [0, 1000]");
  for (size_t u = 0; u < units.size(); ++u) {
    if (units[u].channels != o.channels)
      return InvalidArgument("encode_group: unit " + std::to_string(u) + " has " +
                             std::to_string(units[u].channels) + " channels, options say " +
                             std::to_string(o.channels));
    if (units[u].pixels.size() != size_t(kUnitPixels) * size_t(o.channels))
      return InvalidArgument("encode_group: unit " + std::to_string(u) + " holds " +
                             std::to_string(units[u].pixels.size()) + " bytes, expected " +
                             std::to_string(size_t(kUnitPixels) * size_t(o.channels)));
  }
  return Status::Ok();
}

int64_t norm2(const int16_t* c, int channels) {
  int64_t s = 0;
  for (int ch = 0; ch < channels; ++ch) s += int64_t(c[ch]) * c[ch];
  return s;
}

// Which coefficients stay (spec/codec.md §3): every LL3 average; details by L2 norm.
std::vector<uint8_t> select_coefficients(const std::vector<int16_t>& coeffs, int channels,
                                         const EncodeOptions& o) {
  std::vector<uint8_t> keep(kUnitPixels, 0);
  struct Candidate {
    int64_t norm2;
    int level;
    int pos;
  };
  std::vector<Candidate> candidates;
  for (int r = 0; r < kUnitSize; ++r) {
    for (int c = 0; c < kUnitSize; ++c) {
      const int pos = r * kUnitSize + c;
      const int level = coefficient_level(r, c);
      if (level == 0) { keep[pos] = 1; continue; }
      const int64_t n2 = norm2(&coeffs[size_t(pos) * channels], channels);
      if (n2 > 0) candidates.push_back({n2, level, pos});
    }
  }
  if (o.tau) {
    const double tau2 = *o.tau * *o.tau;
    for (const Candidate& cand : candidates)
      if (double(cand.norm2) >= tau2) keep[cand.pos] = 1;
    return keep;
  }
  const int64_t target = std::llround(o.alpha * kUnitPixels);
  const int64_t budget = std::clamp<int64_t>(target - kAverageCount, 0, int64_t(candidates.size()));
  // A strict total order: larger norm first, then the coarser level, then row-major.
  auto before = [](const Candidate& a, const Candidate& b) {
    if (a.norm2 != b.norm2) return a.norm2 > b.norm2;
    if (a.level != b.level) return a.level > b.level;
    return a.pos < b.pos;
  };
  if (budget < int64_t(candidates.size()))
    std::nth_element(candidates.begin(), candidates.begin() + budget, candidates.end(), before);
  for (int64_t i = 0; i < budget; ++i) keep[candidates[size_t(i)].pos] = 1;
  return keep;
}

void build_significance_map(const std::vector<uint8_t>& keep, StagedUnit& s) {
  EncodedUnit& u = s.unit;
  int nonnull = 0;
  for (int sb = 0; sb < kSubblockCount; ++sb) {
    const int r0 = (sb / kSubblocksPerRow) * kSubblockSize;
    const int c0 = (sb % kSubblocksPerRow) * kSubblockSize;
    uint8_t block[8] = {};
    bool any = false;
    for (int r = 0; r < kSubblockSize; ++r)
      for (int c = 0; c < kSubblockSize; ++c)
        if (keep[size_t(r0 + r) * kUnitSize + c0 + c]) {
          block[r] = uint8_t(block[r] | (1u << c));
          any = true;
        }
    if (!any) { u.tags[size_t(sb)] = 0; continue; }
    ++nonnull;
    u.tags[size_t(sb)] = uint8_t(nonnull & 0xFF);  // the 256th non-null subblock wraps to 0
    u.flags.insert(u.flags.end(), block, block + 8);
    u.offsets.push_back(uint16_t(s.positions.size()));
    for (int r = 0; r < kSubblockSize; ++r)
      for (int c = 0; c < kSubblockSize; ++c)
        if (block[r] >> c & 1) s.positions.push_back(uint16_t((r0 + r) * kUnitSize + c0 + c));
  }
  u.nonnull_subblocks = uint16_t(nonnull);
  u.coefficient_count = uint32_t(s.positions.size());
}

bool is_average(int pos) { return coefficient_level(pos / kUnitSize, pos % kUnitSize) == 0; }

void write_raw_stream(StagedUnit& s, int channels) {
  s.unit.stream.resize(s.positions.size() * size_t(channels));
  for (size_t i = 0; i < s.positions.size(); ++i)
    for (int ch = 0; ch < channels; ++ch)
      s.unit.stream[i * channels + ch] =
          uint8_t(s.coeffs[size_t(s.positions[i]) * channels + ch]);  // int8 two's complement
}

// Weighted squared error of a codebook over its vectors (the pixel-domain error, section 5).
double weighted_error(const codec::Codebook& book, const std::vector<codec::WeightedVector>& v, int ch) {
  double e = 0;
  for (size_t i = 0; i < v.size(); ++i) {
    double d = 0;
    for (int c = 0; c < ch; ++c) {
      const double x = double(v[i].v[c] - book.entries[size_t(book.index[i]) * ch + c]);
      d += x * x;
    }
    e += double(v[i].weight) * d;
  }
  return e;
}

// Splits the 256 entries between averages and details (spec/codec.md §5): each side is
// quantised once with kTrialEntries entries; with the high-rate model D(k) = c k^(-2/C) the
// total error is least when k_avg / k_det = (c_avg / c_det)^(C / (C + 2)).
std::pair<int, int> split_entries(const std::vector<codec::WeightedVector>& avg,
                                  const std::vector<codec::WeightedVector>& det, const EncodeOptions& o) {
  constexpr int kTrialEntries = 64;
  constexpr int kTrialIterations = 4;
  const int ch = o.channels;
  const int64_t na = codec::count_distinct(avg, ch), nd = codec::count_distinct(det, ch);
  if (na + nd <= kColourTableEntries) return {int(na), int(nd)};
  if (na == 0) return {0, kColourTableEntries};
  if (nd == 0) return {kColourTableEntries, 0};
  int ka;
  if (na <= kTrialEntries) {
    ka = int(na);  // the averages fit exactly in the trial size: give them just that
  } else if (nd <= kTrialEntries) {
    ka = kColourTableEntries - int(nd);
  } else {
    const double ea = weighted_error(codec::build_codebook(avg, ch, kTrialEntries, 0, 255, o.seed,
                                                           kTrialIterations, o.threads), avg, ch);
    const double ed = weighted_error(codec::build_codebook(det, ch, kTrialEntries, -127, 127,
                                                           o.seed ^ 0xD37A11ull, kTrialIterations,
                                                           o.threads), det, ch);
    const double ratio = ed > 0 ? std::pow(ea / ed, double(ch) / double(ch + 2)) : 1e9;
    ka = int(std::lround(kColourTableEntries * ratio / (1 + ratio)));
  }
  ka = std::clamp(ka, 1, kColourTableEntries - 1);
  ka = int(std::min<int64_t>(ka, na));
  const int kd = int(std::min<int64_t>(kColourTableEntries - ka, nd));
  ka = int(std::min<int64_t>(kColourTableEntries - kd, na));
  return {ka, kd};
}

ColourTable quantise_group(std::vector<StagedUnit>& staged, const EncodeOptions& o) {
  const int ch = o.channels;
  std::vector<codec::WeightedVector> avg, det;
  for (const StagedUnit& s : staged) {
    for (uint16_t pos : s.positions) {
      codec::WeightedVector v;
      for (int c = 0; c < ch; ++c) v.v[c] = s.coeffs[size_t(pos) * ch + c];
      const int level = coefficient_level(pos / kUnitSize, pos % kUnitSize);
      v.weight = coefficient_weight(level);
      (level == 0 ? avg : det).push_back(v);
    }
  }
  const auto [ka, kd] = split_entries(avg, det, o);
  // Distinct seeds for the two halves so their draws are independent.
  const codec::Codebook books[2] = {
      codec::build_codebook(avg, ch, ka, 0, 255, o.seed, o.kmeans_iterations, o.threads),
      codec::build_codebook(det, ch, kd, -127, 127, o.seed ^ 0xD37A11ull, o.kmeans_iterations,
                            o.threads)};
  ColourTable table;
  table.channels = ch;
  table.average_entries = int(books[0].entries.size()) / ch;
  table.entries = table.average_entries + int(books[1].entries.size()) / ch;
  for (const codec::Codebook& b : books)
    for (int16_t e : b.entries) table.data.push_back(uint8_t(e));
  size_t next[2] = {0, 0};
  for (StagedUnit& s : staged) {
    s.unit.stream.resize(s.positions.size());
    for (size_t i = 0; i < s.positions.size(); ++i) {
      const int side = is_average(s.positions[i]) ? 0 : 1;
      const int base = side == 0 ? 0 : table.average_entries;
      s.unit.stream[i] = uint8_t(base + books[side].index[next[side]++]);
    }
  }
  return table;
}

// ---------------------------------------------------------------------------------------
// Random access

// Built by doubling (t[i] = t[i >> 1] + (i & 1)), which stays within every compiler's
// constant-evaluation budget (clang's default stops a 64 Ki-iteration popcount loop).
constexpr std::array<uint8_t, 1 << 16> make_popcount16() {
  std::array<uint8_t, 1 << 16> t{};
  for (uint32_t i = 1; i < t.size(); ++i) t[i] = uint8_t(t[i >> 1] + (i & 1));
  return t;
}
const std::array<uint8_t, 1 << 16> kPopcount16 = make_popcount16();

template <RankMethod R>
inline uint32_t rank_below(uint64_t flags, int bit) {
  const uint64_t below = flags & ((uint64_t(1) << bit) - 1);
  if constexpr (R == RankMethod::kPopcount) {
    return popcount64(below);
  } else {
    // The paper's table: one access per 16-bit word up to the word holding `bit`, the
    // last one already masked ("padded with zeros from (i', j')").
    uint32_t n = 0;
    for (int w = 0; w <= bit >> 4; ++w) n += kPopcount16[(below >> (16 * w)) & 0xFFFF];
    return n;
  }
}

// Coefficient (row, col) of the Mallat layout into out[0..CH): zero when absent.
template <int CH, bool VQ, RankMethod R, bool Average>
inline void fetch(const UnitView& u, int row, int col, int32_t* out) {
  const unsigned tag = u.tags[(row >> 3) * kSubblocksPerRow + (col >> 3)];
  const int bit = (row & 7) * 8 + (col & 7);
  // Tag 0 is null unless all 256 subblocks are non-null (then only subblock 255 has it).
  if (tag == 0 && u.nonnull_subblocks != kSubblockCount) {
    for (int c = 0; c < CH; ++c) out[c] = 0;
    return;
  }
  const unsigned slot = (tag - 1u) & 0xFFu;
  const uint64_t flags = load_u64le(u.flags + 8 * slot);
  if (!((flags >> bit) & 1)) {
    for (int c = 0; c < CH; ++c) out[c] = 0;
    return;
  }
  const uint32_t index = load_u16le(u.offsets + 2 * slot) + rank_below<R>(flags, bit);
  const uint8_t* e = VQ ? u.table + size_t(u.stream[index]) * CH : u.stream + size_t(index) * CH;
  for (int c = 0; c < CH; ++c) out[c] = Average ? int32_t(e[c]) : int32_t(int8_t(e[c]));
}

// The four children of node (i, j) at tree level `level` given its value.
template <int CH, bool VQ, RankMethod R>
inline void children(const UnitView& u, int level, int i, int j, const int32_t* ll,
                     int32_t (*out)[4]) {
  const int side = kUnitSize >> level;
  int32_t hl[4], lh[4], hh[4];
  fetch<CH, VQ, R, false>(u, i, side + j, hl);
  fetch<CH, VQ, R, false>(u, side + i, j, lh);
  fetch<CH, VQ, R, false>(u, side + i, side + j, hh);
  for (int c = 0; c < CH; ++c) {
    out[0][c] = ll[c] + hl[c] + lh[c] + hh[c];
    out[1][c] = ll[c] - hl[c] + lh[c] - hh[c];
    out[2][c] = ll[c] + hl[c] - lh[c] - hh[c];
    out[3][c] = ll[c] - hl[c] - lh[c] + hh[c];
  }
}

inline uint8_t clamp_byte(int32_t v) { return uint8_t(v < 0 ? 0 : v > 255 ? 255 : v); }

// Levels kHaarLevels .. finest are added: finest = 1 is the pixel, finest = m + 1 the average
// of its aligned 2^m x 2^m block (level of detail), kHaarLevels + 1 the LL3 average alone.
template <int CH, bool VQ, RankMethod R>
void decode_pixel_impl(const UnitView& u, int row, int col, uint8_t* out, int finest = 1) {
  int32_t v[4];
  fetch<CH, VQ, R, true>(u, row >> kHaarLevels, col >> kHaarLevels, v);
  for (int level = kHaarLevels; level >= finest; --level) {
    const int i = row >> level, j = col >> level;
    const int side = kUnitSize >> level;
    int32_t hl[4], lh[4], hh[4];
    fetch<CH, VQ, R, false>(u, i, side + j, hl);
    fetch<CH, VQ, R, false>(u, side + i, j, lh);
    fetch<CH, VQ, R, false>(u, side + i, side + j, hh);
    // Left children take +HL, top children +LH (c1 = LL + HL + LH + HH, ...).
    const int32_t sx = 1 - 2 * ((col >> (level - 1)) & 1);
    const int32_t sy = 1 - 2 * ((row >> (level - 1)) & 1);
    for (int c = 0; c < CH; ++c) v[c] += sx * hl[c] + sy * lh[c] + sx * sy * hh[c];
  }
  for (int c = 0; c < CH; ++c) out[c] = clamp_byte(v[c]);
}

template <int CH, bool VQ, RankMethod R>
void decode_incremental_impl(const UnitView& u, int row, int col, PathCursor& cur, uint8_t* out,
                             DecodeStats* stats) {
  if (cur.unit != u.tags) {
    cur.reset();
    cur.unit = u.tags;
  }
  int hits = 0;
  for (int li = 0; li < kHaarLevels; ++li) {
    const int level = kHaarLevels - li;
    const int i = row >> level, j = col >> level;
    const int32_t key = i * (kUnitSize >> level) + j;
    if (cur.key[li] == key) { ++hits; continue; }
    int32_t parent[4];
    if (li == 0) {
      fetch<CH, VQ, R, true>(u, i, j, parent);
    } else {
      const int q = ((row >> level) & 1) * 2 + ((col >> level) & 1);
      for (int c = 0; c < CH; ++c) parent[c] = cur.value[li - 1][q][c];
    }
    int32_t kids[4][4];
    children<CH, VQ, R>(u, level, i, j, parent, kids);
    for (int k = 0; k < 4; ++k)
      for (int c = 0; c < CH; ++c) cur.value[li][k][c] = int16_t(kids[k][c]);
    cur.key[li] = key;
    for (int below = li + 1; below < kHaarLevels; ++below) cur.key[below] = -1;
  }
  const int q = (row & 1) * 2 + (col & 1);
  for (int c = 0; c < CH; ++c) out[c] = clamp_byte(cur.value[kHaarLevels - 1][q][c]);
  if (stats) {
    ++stats->lookups;
    stats->level_hits += uint64_t(hits);
    stats->level_misses += uint64_t(kHaarLevels - hits);
  }
}

// Picks the instantiation for a view's channel count, VQ mode and rank method.
template <template <int, bool, RankMethod> class Op, typename... Args>
inline void dispatch(const UnitView& u, RankMethod rank, Args&&... args) {
  const bool vq = u.table != nullptr;
  const bool table16 = rank == RankMethod::kTable16;
  if (u.channels == 4) {
    if (vq) table16 ? Op<4, true, RankMethod::kTable16>::run(u, args...)
                    : Op<4, true, RankMethod::kPopcount>::run(u, args...);
    else table16 ? Op<4, false, RankMethod::kTable16>::run(u, args...)
                 : Op<4, false, RankMethod::kPopcount>::run(u, args...);
  } else {
    if (vq) table16 ? Op<3, true, RankMethod::kTable16>::run(u, args...)
                    : Op<3, true, RankMethod::kPopcount>::run(u, args...);
    else table16 ? Op<3, false, RankMethod::kTable16>::run(u, args...)
                 : Op<3, false, RankMethod::kPopcount>::run(u, args...);
  }
}

template <int CH, bool VQ, RankMethod R>
struct PixelOp {
  static void run(const UnitView& u, int row, int col, uint8_t* out, int finest) {
    decode_pixel_impl<CH, VQ, R>(u, row, col, out, finest);
  }
};
template <int CH, bool VQ, RankMethod R>
struct IncrementalOp {
  static void run(const UnitView& u, int row, int col, PathCursor& cur, uint8_t* out,
                  DecodeStats* stats) {
    decode_incremental_impl<CH, VQ, R>(u, row, col, cur, out, stats);
  }
};

// One 8 x 8 block (LL3 node (bi, bj)) from its 64 coefficients, through the tree: level 3
// gives its 2 x 2 children, level 2 their 4 x 4, level 1 the 8 x 8 pixels. The sums are those
// of decode_pixel in another order of the same integer additions: identical results.
template <int CH, bool VQ, RankMethod R>
struct BlockOp {
  static void run(const UnitView& u, int bi, int bj, uint8_t* out, size_t stride) {
    int32_t avg[4];
    fetch<CH, VQ, R, true>(u, bi, bj, avg);
    int32_t l3[4][4];
    children<CH, VQ, R>(u, 3, bi, bj, avg, l3);
    int32_t l2[4][4][4];  // [level-3 child][its child][channel]
    for (int k = 0; k < 4; ++k) children<CH, VQ, R>(u, 2, 2 * bi + (k >> 1), 2 * bj + (k & 1), l3[k], l2[k]);
    for (int y = 0; y < 4; ++y) {
      for (int x = 0; x < 4; ++x) {
        int32_t px[4][4];
        children<CH, VQ, R>(u, 1, 4 * bi + y, 4 * bj + x, l2[(y >> 1) * 2 + (x >> 1)][(y & 1) * 2 + (x & 1)], px);
        for (int q = 0; q < 4; ++q) {
          uint8_t* dst = out + size_t(2 * y + (q >> 1)) * stride + size_t(2 * x + (q & 1)) * CH;
          for (int c = 0; c < CH; ++c) dst[c] = clamp_byte(px[q][c]);
        }
      }
    }
  }
};

std::string at_subblock(int sb) {
  return "subblock " + std::to_string(sb) + " (row " + std::to_string(sb / kSubblocksPerRow) +
         ", col " + std::to_string(sb % kSubblocksPerRow) + ")";
}

}  // namespace

// -----------------------------------------------------------------------------------------

StatusOr<EncodedGroup> encode_group(std::span<const UnitImage> units, const EncodeOptions& options) {
  SLF_RETURN_IF_ERROR(validate_options(units, options));
  const int ch = options.channels;
  std::vector<StagedUnit> staged(units.size());
  parallel_for(0, int64_t(units.size()), [&](int64_t u) {
    StagedUnit& s = staged[size_t(u)];
    s.coeffs.resize(size_t(kUnitPixels) * ch);
    codec::forward_haar(units[size_t(u)].pixels.data(), ch, s.coeffs.data());
    build_significance_map(select_coefficients(s.coeffs, ch, options), s);
  }, options.threads);

  EncodedGroup group;
  if (options.vq) group.table = quantise_group(staged, options);
  else
    for (StagedUnit& s : staged) write_raw_stream(s, ch);
  group.units.reserve(staged.size());
  for (StagedUnit& s : staged) group.units.push_back(std::move(s.unit));
  return group;
}

std::vector<uint8_t> serialise_offsets(const EncodedUnit& unit) {
  std::vector<uint8_t> out(unit.offsets.size() * 2);
  for (size_t i = 0; i < unit.offsets.size(); ++i) store_u16le(&out[2 * i], unit.offsets[i]);
  return out;
}

UnitView make_view(const EncodedUnit& unit, const std::vector<uint8_t>& offsets_le,
                   const ColourTable* table, int channels) {
  UnitView v;
  v.tags = unit.tags.data();
  v.flags = unit.flags.data();
  v.offsets = offsets_le.data();
  v.stream = unit.stream.data();
  v.nonnull_subblocks = unit.nonnull_subblocks;
  v.coefficient_count = unit.coefficient_count;
  v.channels = channels;
  v.stream_bytes = unit.stream.size();
  if (table) {
    v.table = table->data.data();
    v.table_entries = table->entries;
  }
  return v;
}

namespace {

// check_unit's checks of the header fields and pointers (everything but the unit's bytes).
Status check_unit_head(const UnitView& u) {
  if (u.channels != 3 && u.channels != 4)
    return FormatError("unit: channels must be 3 or 4, got " + std::to_string(u.channels));
  if (!u.tags) return InvalidArgument("unit: no tag table");
  if (u.nonnull_subblocks > kSubblockCount)
    return FormatError("unit: " + std::to_string(u.nonnull_subblocks) +
                       " non-null subblocks declared, at most 256 exist");
  if (u.coefficient_count > uint32_t(kUnitPixels))
    return FormatError("unit: " + std::to_string(u.coefficient_count) +
                       " coefficients declared, at most 16384 exist");
  if (u.nonnull_subblocks > 0 && (!u.flags || !u.offsets))
    return InvalidArgument("unit: flag blocks or offsets missing");
  if (u.coefficient_count > 0 && !u.stream) return InvalidArgument("unit: stream missing");
  if (u.table) {
    if (u.table_entries < 1 || u.table_entries > kColourTableEntries)
      return FormatError("unit: colour table has " + std::to_string(u.table_entries) +
                         " entries, expected 1..256");
  } else if (u.table_entries != 0) {
    return InvalidArgument("unit: table_entries set without a colour table");
  }
  return Status::Ok();
}

}  // namespace

namespace {

// check_unit's rules over scan positions [0, end): their tags, flag blocks, offsets and stream
// entries. end = 256 is check_unit; a shorter prefix drops the totals' equalities (the rest of
// the unit may add non-null subblocks and coefficients) but keeps their bounds.
Status check_unit_prefix(const UnitView& u, int end) {
  SLF_RETURN_IF_ERROR(check_unit_head(u));
  const bool whole = end == kSubblockCount;
  const std::string least = whole ? "" : "at least ";
  const bool all = u.nonnull_subblocks == kSubblockCount;
  int seen = 0;
  for (int sb = 0; sb < end; ++sb) {
    const int tag = u.tags[sb];
    if (all) {
      if (tag != ((sb + 1) & 0xFF))
        return FormatError("unit: tag table byte " + std::to_string(sb) + " (" + at_subblock(sb) +
                           ") is " + std::to_string(tag) + ", expected " +
                           std::to_string((sb + 1) & 0xFF) + " (all 256 subblocks non-null)");
      ++seen;
      continue;
    }
    if (tag == 0) continue;
    if (tag != seen + 1)
      return FormatError("unit: tag table byte " + std::to_string(sb) + " (" + at_subblock(sb) +
                         ") is " + std::to_string(tag) + ", expected " + std::to_string(seen + 1) +
                         " (tags count non-null subblocks in scan order)");
    ++seen;
  }
  if (whole ? seen != u.nonnull_subblocks : seen > u.nonnull_subblocks)
    return FormatError("unit: tag table has " + least + std::to_string(seen) +
                       " non-null subblocks, header says " + std::to_string(u.nonnull_subblocks));
  uint32_t running = 0;
  for (int slot = 0; slot < seen; ++slot) {
    const uint64_t flags = load_u64le(u.flags + 8 * slot);
    if (flags == 0)
      return FormatError("unit: flag block " + std::to_string(slot) + " (byte offset " +
                         std::to_string(8 * slot) + ") is all zero in a non-null subblock");
    const uint16_t off = load_u16le(u.offsets + 2 * slot);
    if (off != running)
      return FormatError("unit: offset " + std::to_string(slot) + " (byte offset " +
                         std::to_string(2 * slot) + ") is " + std::to_string(off) +
                         ", expected " + std::to_string(running) +
                         " (the coefficients flagged before it)");
    running += popcount64(flags);
  }
  if (whole ? running != u.coefficient_count : running > u.coefficient_count)
    return FormatError("unit: flag blocks mark " + least + std::to_string(running) +
                       " coefficients, header says " + std::to_string(u.coefficient_count));
  const uint64_t need = uint64_t(running) * (u.table ? 1 : uint64_t(u.channels));
  if (u.stream_bytes != UnitView::kUnknownStreamBytes && need > u.stream_bytes)
    return Truncated("unit: stream needs " + least + std::to_string(need) + " bytes, " +
                     std::to_string(u.stream_bytes) + " available");
  if (u.table) {
    for (uint32_t i = 0; i < running; ++i)
      if (u.stream[i] >= u.table_entries)
        return FormatError("unit: stream byte " + std::to_string(i) + " is colour index " +
                           std::to_string(u.stream[i]) + ", the table has " +
                           std::to_string(u.table_entries) + " entries");
  }
  return Status::Ok();
}

}  // namespace

Status check_unit(const UnitView& u) { return check_unit_prefix(u, kSubblockCount); }

// What decode_block_average at coarsening 3 reads: subblocks 0, 1, 16, 17, below position 18.
Status check_unit_averages(const UnitView& u) { return check_unit_prefix(u, kAverageSubblockEnd); }

void decode_pixel(const UnitView& unit, int row, int col, uint8_t* out, RankMethod rank) {
  dispatch<PixelOp>(unit, rank, row & (kUnitSize - 1), col & (kUnitSize - 1), out, 1);
}

void decode_block_average(const UnitView& unit, int row, int col, int coarsening, uint8_t* out, RankMethod rank) {
  const int m = coarsening < 0 ? 0 : coarsening > kHaarLevels ? kHaarLevels : coarsening;
  dispatch<PixelOp>(unit, rank, row & (kUnitSize - 1), col & (kUnitSize - 1), out, m + 1);
}

void decode_pixel_incremental(const UnitView& unit, int row, int col, PathCursor& cursor,
                              uint8_t* out, RankMethod rank, DecodeStats* stats) {
  dispatch<IncrementalOp>(unit, rank, row & (kUnitSize - 1), col & (kUnitSize - 1), cursor, out,
                          stats);
}

void decode_unit(const UnitView& u, uint8_t* out) {
  const int ch = u.channels;
  std::vector<int16_t> coeffs(size_t(kUnitPixels) * ch, 0);
  const bool all = u.nonnull_subblocks == kSubblockCount;
  for (int sb = 0; sb < kSubblockCount; ++sb) {
    const unsigned tag = u.tags[sb];
    if (tag == 0 && !all) continue;
    const unsigned slot = (tag - 1u) & 0xFFu;
    uint64_t flags = load_u64le(u.flags + 8 * slot);
    uint32_t index = load_u16le(u.offsets + 2 * slot);
    const int r0 = (sb / kSubblocksPerRow) * kSubblockSize;
    const int c0 = (sb % kSubblocksPerRow) * kSubblockSize;
    for (; flags; flags &= flags - 1, ++index) {
      const int bit = std::countr_zero(flags);
      const int row = r0 + bit / 8, col = c0 + bit % 8;
      const bool average = coefficient_level(row, col) == 0;
      const uint8_t* e = u.table ? u.table + size_t(u.stream[index]) * ch : u.stream + size_t(index) * ch;
      int16_t* dst = &coeffs[(size_t(row) * kUnitSize + col) * ch];
      for (int c = 0; c < ch; ++c) dst[c] = average ? int16_t(e[c]) : int16_t(int8_t(e[c]));
    }
  }
  codec::inverse_haar(coeffs.data(), ch, out);
}

void decode_region(const UnitView& u, int row0, int col0, int rows, int cols, uint8_t* out, size_t stride) {
  const size_t ch = size_t(u.channels);
  if ((row0 | col0 | rows | cols) % kSubblockSize != 0) {
    for (int r = 0; r < rows; ++r)
      for (int c = 0; c < cols; ++c) decode_pixel(u, row0 + r, col0 + c, out + size_t(r) * stride + size_t(c) * ch);
    return;
  }
  for (int r = 0; r < rows; r += kSubblockSize)
    for (int c = 0; c < cols; c += kSubblockSize)
      dispatch<BlockOp>(u, RankMethod::kPopcount, (row0 + r) / kSubblockSize, (col0 + c) / kSubblockSize,
                        out + size_t(r) * stride + size_t(c) * ch, stride);
}

double unit_alpha(const EncodedUnit& unit) { return double(unit.coefficient_count) / kUnitPixels; }
double unit_beta(const EncodedUnit& unit) { return double(unit.nonnull_subblocks) / kSubblockCount; }

uint64_t unit_coded_bytes(const EncodedUnit& unit, bool vq, int channels) {
  return uint64_t(unit.coefficient_count) * (vq ? 1u : uint64_t(channels)) +
         10u * uint64_t(unit.nonnull_subblocks) + uint64_t(kSubblockCount);
}

double unit_rho(const EncodedUnit& unit, bool vq, int channels) {
  return double(unit_coded_bytes(unit, vq, channels)) / (double(kUnitPixels) * channels);
}

uint64_t group_coded_bytes(const EncodedGroup& group, int channels) {
  uint64_t bytes = group.table ? uint64_t(group.table->entries) * uint64_t(channels) : 0;
  for (const EncodedUnit& u : group.units) bytes += unit_coded_bytes(u, group.table.has_value(), channels);
  return bytes;
}

}  // namespace slf
