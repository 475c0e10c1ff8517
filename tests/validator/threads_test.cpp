// The validator's report does not depend on how it runs (issue 15 item 5): threads and the
// block size of streamed unit data change only the speed. Larger files than the crafted corpus
// (513 units, several stream blocks, units across block boundaries), each storage of the unit
// data, and damaged copies of them: coefficient and structure bytes, the zstd stream itself.
#include <gtest/gtest.h>
#include <zstd.h>

#include <unistd.h>

#include <filesystem>
#include <random>
#include <string>

#include "format/core/bytes.h"
#include "format/core/file_io.h"
#include "tests/validator/corpus.h"
#include "validator/issue_codes.h"
#include "validator/validator.h"

namespace slf {
namespace {

using corpus::Bytes;

// zstd without a declared content size, as the writer streams it (the validator streams such
// frames through its small buffer).
Bytes zstd_unsized(const Bytes& raw) {
  ZSTD_CCtx* c = ZSTD_createCCtx();
  ZSTD_CCtx_setParameter(c, ZSTD_c_contentSizeFlag, 0);
  Bytes out(ZSTD_compressBound(raw.size()));
  ZSTD_inBuffer in{raw.data(), raw.size(), 0};
  ZSTD_outBuffer o{out.data(), out.size(), 0};
  const size_t left = ZSTD_compressStream2(c, &o, &in, ZSTD_e_end);
  ZSTD_freeCCtx(c);
  EXPECT_EQ(left, 0u);
  out.resize(o.pos);
  return out;
}

std::string describe(const validator::Report& r) {
  std::string s = std::to_string(r.issues.size()) + " issues, " + std::to_string(r.suppressed) + " suppressed";
  for (const auto& i : r.issues)
    s += "\n  " + std::to_string(i.code) + " @" + std::to_string(i.offset) + " " + i.message;
  return s;
}

void expect_same_whatever_the_threads(const Bytes& file, const std::string& what, validator::Limits one = {}) {
  one.threads = 1;
  const validator::Report reference = validator::validate_bytes(file, one);
  for (auto [threads, block] : {std::pair{1, uint64_t(68352)}, {2, uint64_t(68352)}, {2, uint64_t(1) << 20}, {3, uint64_t(100000)}}) {
    validator::Limits l = one;
    l.threads = threads;
    l.unit_block_bytes = block;
    const validator::Report r = validator::validate_bytes(file, l);
    ASSERT_EQ(describe(r), describe(reference)) << what << ", " << threads << " threads, blocks of " << block;
  }
}

TEST(ValidatorThreads, SameReportForAnyThreadCountAndBlockSize) {
  std::mt19937 rng(15);
  int invalid = 0, total = 0, unit_codes = 0;
  for (auto [zstd, frames] : {std::pair{true, 0u}, {true, 4u}, {false, 0u}, {false, 8u}}) {
    auto base = corpus::make_base_file({.zstd_units = zstd, .unit_frame_units = frames, .positional_level = 4});
    ASSERT_TRUE(base.ok()) << base.status().to_string();
    const std::string name = std::string(zstd ? "zstd" : "none") + ", frames of " + std::to_string(frames);
    expect_same_whatever_the_threads(*base, name);
    ASSERT_TRUE(validator::validate_bytes(*base).issues.empty()) << name;
    const corpus::RawFile original = corpus::split(*base);
    corpus::RawFile probe = original;
    const corpus::RawChunk& udat = *probe.find("UDAT");
    ASSERT_GT(udat.raw_length, 3u * 68352) << name << ": the unit data spans several stream blocks";
    if (zstd && frames == 0) {
      // Decoded bytes damaged and the stream rebuilt; then the stream itself cut or flipped.
      const Bytes raw = [&] {
        Bytes r(size_t(udat.raw_length));
        EXPECT_EQ(ZSTD_decompress(r.data(), r.size(), udat.stored.data(), udat.stored.size()), r.size());
        return r;
      }();
      for (int m = 0; m < 24; ++m) {
        corpus::RawFile f = original;
        Bytes r = raw;
        for (int k = 0; k < 1 + m % 5; ++k) r[rng() % r.size()] = uint8_t(m % 3 == 0 ? 0 : m % 3 == 1 ? 255 : rng());
        if (m % 6 == 5) r.resize(r.size() - 1 - rng() % 500);
        f.find("UDAT")->stored = zstd_unsized(r);
        f.find("UDAT")->raw_length = m % 12 == 11 ? raw.size() : r.size();
        const Bytes file = corpus::build(f);
        const validator::Report rep = validator::validate_bytes(file);
        invalid += !rep.valid();
        for (const auto& i : rep.issues) unit_codes += i.code >= 4000 && i.code < 6000;
        ++total;
        expect_same_whatever_the_threads(file, name + ", damaged units " + std::to_string(m));
      }
      for (int m = 0; m < 6; ++m) {
        corpus::RawFile f = original;
        Bytes& s = f.find("UDAT")->stored;
        if (m < 3)
          s.resize(s.size() - 1 - rng() % (s.size() / 2));
        else
          s[8 + rng() % (s.size() - 8)] ^= 0x10;
        const Bytes file = corpus::build(f);
        invalid += !validator::validate_bytes(file).valid();
        ++total;
        expect_same_whatever_the_threads(file, name + ", damaged stream " + std::to_string(m));
      }
    } else {
      // Stored bytes flipped with fresh chunk CRCs (framed: the frames' CRCs then fail).
      for (int m = 0; m < 12; ++m) {
        corpus::RawFile f = original;
        Bytes& s = f.find("UDAT")->stored;
        for (int k = 0; k < 1 + m % 4; ++k) s[rng() % s.size()] ^= uint8_t(1 << (rng() % 8));
        const Bytes file = corpus::build(f);
        invalid += !validator::validate_bytes(file).valid();
        ++total;
        expect_same_whatever_the_threads(file, name + ", flipped " + std::to_string(m));
      }
    }
  }
  EXPECT_GT(unit_codes, 10) << "the damaged units reach the unit checks";
  EXPECT_GT(invalid, total / 2) << invalid << " of " << total << " damaged files were invalid";
}

// With threads the chunk CRCs are summed beside the contents, UDAT is decoded before CTAB is
// checked and the file is read rather than mapped: CRC and table issues still come first, the
// memory limit still counts the chunks in the passes' order, and a file gives the report its
// bytes give.
TEST(ValidatorThreads, TablePassLimitsAndFilesSameForAnyThreadCount) {
  auto made = corpus::make_base_file({.zstd_units = true, .positional_level = 4});
  ASSERT_TRUE(made.ok()) << made.status().to_string();
  corpus::RawFile original = corpus::split(*made);
  for (const char* type : {"CTAB", "UIDX"}) {  // through zstd as well, as the writer stores them
    corpus::RawChunk& chunk = *original.find(type);
    ASSERT_EQ(chunk.coding, 0);
    chunk.stored = zstd_unsized(chunk.stored);
    chunk.coding = 1;
  }
  const Bytes built = corpus::build(original);
  ASSERT_TRUE(validator::validate_bytes(built).issues.empty());
  const Bytes* base = &built;
  int crc_issues = 0, limit_issues = 0;
  for (int m = 0; m < 8; ++m) {
    Bytes file = *base;
    // Stored bytes changed without their chunk CRC: a chunk CRC issue and the contents' own.
    const int entry = corpus::find_entry(file, m % 2 ? "FDSC" : "CTAB");
    ASSERT_GE(entry, 0);
    const uint64_t e = corpus::entry_offset(file, uint32_t(entry));
    const uint64_t offset = load_u64le(file.data() + e + 16), stored = load_u64le(file.data() + e + 24);
    file[size_t(offset + (m % 2 ? 11 + m % 5 : stored / 2 + m))] ^= 0x40;
    if (m >= 4) {  // and a table issue after it: a reserved field of the last entry
      file[size_t(corpus::entry_offset(file, uint32_t(corpus::find_entry(file, "UIDX")) ) + 13)] = 1;
      corpus::fix_table_crc(file);
    }
    for (size_t cap : {size_t(0), size_t(1), size_t(16)}) {
      validator::Limits l;
      l.max_issues_per_code = cap;
      const validator::Report r = validator::validate_bytes(file, l);
      crc_issues += r.has_code(validator::code::kChunkCrc);
      expect_same_whatever_the_threads(file, "CRC case " + std::to_string(m) + ", cap " + std::to_string(cap), l);
    }
  }
  // A memory limit between the chunks' sizes: which chunk is refused depends on the order.
  const uint64_t ctab = original.chunks[size_t(corpus::find_entry(*base, "CTAB"))].raw_length;
  const uint64_t uidx = original.chunks[size_t(corpus::find_entry(*base, "UIDX"))].raw_length;
  const uint64_t udat = original.chunks[size_t(corpus::find_entry(*base, "UDAT"))].raw_length;
  for (uint64_t memory : {ctab, ctab + uidx, ctab + uidx + udat - 1, uidx + udat, udat}) {
    validator::Limits l;
    l.max_memory_bytes = memory + 4096;  // and the small chunks
    limit_issues += validator::validate_bytes(*base, l).has_code(validator::code::kChunkLimit);
    expect_same_whatever_the_threads(*base, "memory limit " + std::to_string(memory), l);
  }
  EXPECT_GT(crc_issues, 0);
  EXPECT_GT(limit_issues, 0);
  // validate_file reads the file (or maps it): the report of its bytes, on any threads.
  const std::filesystem::path path =
      std::filesystem::temp_directory_path() / ("slf_threads_test_" + std::to_string(getpid()) + ".slf");
  Bytes damaged = built;
  damaged[size_t(load_u64le(damaged.data() + corpus::entry_offset(damaged, 0) + 16) + 100)] ^= 1;
  for (const Bytes* f : {base, static_cast<const Bytes*>(&damaged)}) {
    ASSERT_TRUE(write_file_atomic(path.string(), f->data(), f->size()).ok());
    validator::Limits one;
    one.threads = 1;
    const std::string reference = describe(validator::validate_bytes(*f, one));
    for (int threads : {1, 2}) {
      validator::Limits l;
      l.threads = threads;
      auto r = validator::validate_file(path.string(), l);
      ASSERT_TRUE(r.ok()) << r.status().to_string();
      EXPECT_EQ(describe(*r), reference) << threads << " threads";
    }
  }
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace slf
