// The validator's report does not depend on how it runs (issue 15 item 5): threads and the
// block size of streamed unit data change only the speed. Larger files than the crafted corpus
// (513 units, several stream blocks, units across block boundaries), each storage of the unit
// data, and damaged copies of them: coefficient and structure bytes, the zstd stream itself.
#include <gtest/gtest.h>
#include <zstd.h>

#include <random>
#include <string>

#include "tests/validator/corpus.h"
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

void expect_same_whatever_the_threads(const Bytes& file, const std::string& what) {
  validator::Limits one;
  one.threads = 1;
  const validator::Report reference = validator::validate_bytes(file, one);
  for (auto [threads, block] : {std::pair{1, uint64_t(68352)}, {2, uint64_t(68352)}, {2, uint64_t(1) << 20}, {3, uint64_t(100000)}}) {
    validator::Limits l;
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

}  // namespace
}  // namespace slf
