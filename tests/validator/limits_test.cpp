// What hostile files can make the validator (and the reader) spend: each crafted file pushes
// one limit of spec/validator.md "Limits"; the work runs in a forked child whose peak RSS
// growth and time are measured.
#include <gtest/gtest.h>
#include <zstd.h>

#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstring>
#include <filesystem>
#include <functional>

#include "format/core/bytes.h"
#include "format/core/file_io.h"
#include "tests/validator/corpus.h"
#include "validator/issue_codes.h"
#include "validator/validator.h"
#ifdef SLF_HAVE_READER
#include "slf/field.h"
#endif

namespace slf {
namespace {

using corpus::Bytes;
namespace c = validator::code;

struct Spent {
  bool ran = false;
  bool result = false;
  long rss_growth_kb = 0;
  double seconds = 0;
};

// Runs fn in a child process; fn's result, the child's peak-RSS growth and its time come back.
Spent measure(const std::function<bool()>& fn) {
  int fds[2];
  if (pipe(fds) != 0) return {};
  const pid_t pid = fork();
  if (pid == 0) {
    close(fds[0]);
    rusage before{}, after{};
    getrusage(RUSAGE_SELF, &before);
    const auto t0 = std::chrono::steady_clock::now();
    Spent s;
    s.result = fn();
    s.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    getrusage(RUSAGE_SELF, &after);
    s.rss_growth_kb = after.ru_maxrss - before.ru_maxrss;
    s.ran = true;
    [[maybe_unused]] ssize_t n = write(fds[1], &s, sizeof s);
    _exit(0);
  }
  close(fds[1]);
  Spent s;
  if (read(fds[0], &s, sizeof s) != ssize_t(sizeof s)) s.ran = false;
  close(fds[0]);
  int status = 0;
  waitpid(pid, &status, 0);
  return s;
}

const Bytes& base() {
  static const Bytes b = [] {
    auto made = corpus::make_base_file();
    return made.ok() ? std::move(made).value() : Bytes{};
  }();
  return b;
}

// A zstd frame of `zeros` zero bytes, streamed (nothing of that size is allocated).
Bytes zero_bomb(uint64_t zeros, bool content_size) {
  ZSTD_CCtx* cx = ZSTD_createCCtx();
  ZSTD_CCtx_setParameter(cx, ZSTD_c_compressionLevel, 1);
  if (content_size) ZSTD_CCtx_setPledgedSrcSize(cx, zeros);
  else ZSTD_CCtx_setParameter(cx, ZSTD_c_contentSizeFlag, 0);
  const Bytes chunk(1 << 20, 0);
  Bytes out;
  Bytes buf(ZSTD_CStreamOutSize());
  for (uint64_t done = 0; done < zeros;) {
    const size_t n = size_t(std::min<uint64_t>(chunk.size(), zeros - done));
    done += n;
    ZSTD_inBuffer in{chunk.data(), n, 0};
    const ZSTD_EndDirective mode = done == zeros ? ZSTD_e_end : ZSTD_e_continue;
    size_t left;
    do {
      ZSTD_outBuffer o{buf.data(), buf.size(), 0};
      left = ZSTD_compressStream2(cx, &o, &in, mode);
      out.insert(out.end(), buf.begin(), buf.begin() + long(o.pos));
    } while (mode == ZSTD_e_end ? left != 0 : in.pos < in.size);
  }
  ZSTD_freeCCtx(cx);
  return out;
}

// 1 GiB of zeros without a declared content size, made once.
const Bytes& gib_bomb() {
  static const Bytes b = zero_bomb(uint64_t(1) << 30, false);
  return b;
}

Bytes with_meta(const Bytes& stored, uint64_t raw_length) {
  corpus::RawFile f = corpus::split(base());
  corpus::RawChunk& m = *f.find("meta");
  m.coding = 1;
  m.stored = stored;
  m.raw_length = raw_length;
  return corpus::build(f);
}

constexpr long kSmallKb = 48 * 1024;  // what checking a hostile few-KB file may add to the peak

void expect_refused_cheaply(const Bytes& file, int code, const validator::Limits& limits = {}) {
  const Spent s = measure([&] { return validator::validate_bytes(file, limits).has_code(code); });
  ASSERT_TRUE(s.ran);
  EXPECT_TRUE(s.result) << "code " << code << " not reported";
  EXPECT_LT(s.rss_growth_kb, kSmallKb) << "code " << code;
  EXPECT_LT(s.seconds, 5.0) << "code " << code;
}

TEST(ValidatorLimits, RawLength2To40IsRefusedBeforeAllocation) {
  expect_refused_cheaply(with_meta(zero_bomb(4096, false), uint64_t(1) << 40), c::kChunkLimit);
}

TEST(ValidatorLimits, FrameDeclaring2To40BytesIsRefusedBeforeAllocation) {
  // A frame whose header declares 2^40 bytes, given as a 4 KiB chunk: the header is not trusted.
  Bytes lying = zero_bomb(4096, false);
  // Frame header descriptor (byte 4): no content size, no single segment, so a window
  // descriptor follows at 5; set the 8-byte content size field and insert it after that.
  ASSERT_EQ(lying[4], 0);
  lying[4] = 0xC0;
  const uint8_t fcs[8] = {0, 0, 0, 0, 0, 1, 0, 0};  // 2^40, little-endian
  lying.insert(lying.begin() + 6, fcs, fcs + 8);
  ASSERT_EQ(ZSTD_getFrameContentSize(lying.data(), lying.size()), uint64_t(1) << 40);
  expect_refused_cheaply(with_meta(lying, 4096), c::kZstdContentSize);
}

TEST(ValidatorLimits, RatioBombStopsAtRawLength) {
  // 1 GiB of zeros in ~40 KB, declared as 64 bytes: decoding stops one byte past raw_length.
  const Bytes& bomb = gib_bomb();
  EXPECT_LT(bomb.size(), 200000u);
  expect_refused_cheaply(with_meta(bomb, 64), c::kZstdLength);
}

TEST(ValidatorLimits, RatioBombAboveTheChunkLimitIsNotDecoded) {
  validator::Limits limits;
  limits.max_chunk_bytes = 16 << 20;
  expect_refused_cheaply(with_meta(gib_bomb(), uint64_t(1) << 30), c::kChunkLimit, limits);
}

TEST(ValidatorLimits, DecodedBytesStayWithinTheLimit) {
  // A bomb the limits allow is decoded: the peak grows by about raw_length, no more.
  validator::Limits limits;
  limits.max_chunk_bytes = 64 << 20;
  const Bytes file = with_meta(zero_bomb(64 << 20, true), 64 << 20);
  const Spent s = measure([&] { return validator::validate_bytes(file, limits).has_code(c::kMetaTrailing); });
  ASSERT_TRUE(s.ran);
  EXPECT_TRUE(s.result);
  EXPECT_LT(s.rss_growth_kb, (64 << 10) + kSmallKb);
}

TEST(ValidatorLimits, UnitCount2To32IsNotChecked) {
  corpus::RawFile f = corpus::split(base());
  Bytes& d = f.content("FDSC");
  d[0] = 1;  // explicit mesh: any vertex count
  d[1] = d[2] = 0;
  store_u64le(&d[16], uint64_t(1) << 33);  // 2 spheres per unit at level 5
  store_u64le(&d[24], uint64_t(1) << 32);
  expect_refused_cheaply(corpus::build(f), c::kFieldLimit);
}

TEST(ValidatorLimits, TriangleCount2To40IsNotDecoded) {
  corpus::RawFile f = corpus::split(base());
  store_u64le(&f.content("PMSH")[16], uint64_t(1) << 40);
  expect_refused_cheaply(corpus::build(f), c::kMeshLimit);
}

const Bytes& proxy_base() {
  static const Bytes b = [] {
    auto made = corpus::make_base_file({.proxy = true});
    return made.ok() ? std::move(made).value() : Bytes{};
  }();
  return b;
}

Bytes proxy_triangles_2_40() {
  corpus::RawFile f = corpus::split(proxy_base());
  store_u64le(&f.content("prxy")[16], uint64_t(1) << 40);
  return corpus::build(f);
}

TEST(ValidatorLimits, ProxyTriangleCount2To40IsNotDecoded) {
  ASSERT_FALSE(proxy_base().empty());
  expect_refused_cheaply(proxy_triangles_2_40(), c::kProxyLimit);
}

TEST(ValidatorLimits, MetadataCount2To30IsNotRead) {
  corpus::RawFile f = corpus::split(base());
  store_u32le(&f.content("meta")[0], 1u << 30);
  expect_refused_cheaply(corpus::build(f), c::kMetaLimit);
}

#ifdef SLF_HAVE_READER
// The reader, on the same hostile files, fails without spending more than the validator.
TEST(ReaderLimits, HostileFilesFailCheaply) {
  corpus::RawFile units = corpus::split(base());
  store_u64le(&units.content("FDSC")[24], uint64_t(1) << 32);
  const std::vector<Bytes> files = {with_meta(zero_bomb(4096, false), uint64_t(1) << 40),
                                    with_meta(gib_bomb(), 64),
                                    corpus::build(units),
                                    proxy_triangles_2_40()};
  for (size_t i = 0; i < files.size(); ++i) {
    const auto path = std::filesystem::temp_directory_path() /
                      ("slf_reader_limits_" + std::to_string(getpid()) + "_" + std::to_string(i) + ".slf");
    ASSERT_TRUE(write_file_atomic(path.string(), files[i].data(), files[i].size()).ok());
    const Spent s = measure([&] {
      OpenOptions o;
      o.eager = true;
      auto field = Field::Open(path.string(), o);
      return !field.ok();
    });
    std::filesystem::remove(path);
    ASSERT_TRUE(s.ran) << "file " << i;
    EXPECT_TRUE(s.result) << "reader accepted hostile file " << i;
    EXPECT_LT(s.rss_growth_kb, kSmallKb) << "file " << i;
    EXPECT_LT(s.seconds, 5.0) << "file " << i;
  }
}
#endif

}  // namespace
}  // namespace slf
