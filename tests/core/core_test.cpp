#include <gtest/gtest.h>

#include <atomic>
#include <cstring>
#include <filesystem>
#include <vector>

#include "format/core/checked.h"
#include "format/core/crc32c.h"
#include "format/core/file_io.h"
#include "format/core/memory.h"
#include "format/core/parallel.h"
#include "format/core/status.h"

namespace slf {
namespace {

TEST(Crc32c, KnownVectors) {
  // RFC 3720 B.4 test vectors.
  EXPECT_EQ(crc32c("123456789", 9), 0xE3069283u);
  std::vector<uint8_t> zeros(32, 0), ones(32, 0xFF), inc(32);
  for (int i = 0; i < 32; ++i) inc[i] = uint8_t(i);
  EXPECT_EQ(crc32c(zeros.data(), 32), 0x8A9136AAu);
  EXPECT_EQ(crc32c(ones.data(), 32), 0x62A8AB43u);
  EXPECT_EQ(crc32c(inc.data(), 32), 0x46DD794Eu);
}

TEST(Crc32c, IncrementalEqualsWhole) {
  std::vector<uint8_t> data(1000);
  for (size_t i = 0; i < data.size(); ++i) data[i] = uint8_t(i * 7 + 3);
  uint32_t whole = crc32c(data.data(), data.size());
  for (size_t split : {0u, 1u, 7u, 8u, 9u, 500u, 999u, 1000u}) {
    uint32_t c = crc32c(data.data(), split);
    c = crc32c(data.data() + split, data.size() - split, c);
    EXPECT_EQ(c, whole) << split;
  }
}

// Both implementations give the same CRC for every length and alignment (the hardware path
// treats a misaligned head, whole words and a tail separately), continued or not.
TEST(Crc32c, HardwareAndSoftwareAgree) {
  std::vector<uint8_t> data(600);
  uint32_t x = 12345;
  for (auto& b : data) b = uint8_t((x = x * 1103515245u + 12345u) >> 23);
  EXPECT_EQ(crc32c_software("123456789", 9), 0xE3069283u);
  if (!crc32c_hardware_available()) GTEST_SKIP() << "no SSE4.2 on this CPU: software only";
  EXPECT_EQ(crc32c_hardware("123456789", 9), 0xE3069283u);
  for (size_t offset = 0; offset < 8; ++offset)
    for (size_t n = 0; n + offset <= data.size(); n += (n < 40 ? 1 : 37)) {
      ASSERT_EQ(crc32c_hardware(data.data() + offset, n), crc32c_software(data.data() + offset, n)) << offset << " " << n;
      ASSERT_EQ(crc32c_hardware(data.data() + offset, n, 0xDEADBEEF), crc32c_software(data.data() + offset, n, 0xDEADBEEF));
    }
  // Long inputs: the hardware path sums three streams of 8,192 and of 256 bytes and joins them.
  std::vector<uint8_t> big(3 * 8192 * 3 + 3 * 256 * 2 + 77);
  for (auto& b : big) b = uint8_t((x = x * 1103515245u + 12345u) >> 23);
  for (size_t n : {size_t(767), size_t(768), size_t(769), size_t(3 * 8192 - 1), size_t(3 * 8192), size_t(3 * 8192 + 800),
                   size_t(6 * 8192 + 3 * 256), big.size() - 3})
    for (size_t offset : {size_t(0), size_t(3)}) {
      ASSERT_EQ(crc32c_hardware(big.data() + offset, n), crc32c_software(big.data() + offset, n)) << offset << " " << n;
      ASSERT_EQ(crc32c_hardware(big.data() + offset, n, 0x1234567u), crc32c_software(big.data() + offset, n, 0x1234567u));
    }
}

TEST(Crc32c, CombineJoinsPieces) {
  std::vector<uint8_t> data(70000);
  uint32_t x = 777;
  for (auto& b : data) b = uint8_t((x = x * 1103515245u + 12345u) >> 23);
  const uint32_t whole = crc32c(data.data(), data.size());
  for (size_t split : {size_t(0), size_t(1), size_t(7), size_t(4096), size_t(33333), data.size() - 1, data.size()})
    EXPECT_EQ(crc32c_combine(crc32c(data.data(), split), crc32c(data.data() + split, data.size() - split),
                             data.size() - split),
              whole)
        << split;
}

TEST(Checked, OverflowIsDetected) {
  EXPECT_FALSE(checked_add(UINT64_MAX, 1).has_value());
  EXPECT_FALSE(checked_mul(uint64_t(1) << 40, uint64_t(1) << 40).has_value());
  EXPECT_EQ(*checked_mul3(2, 3, 4), 24u);
  EXPECT_TRUE(range_within(0, 10, 10));
  EXPECT_FALSE(range_within(5, 6, 10));
  EXPECT_FALSE(range_within(UINT64_MAX, 2, 10));
  EXPECT_FALSE(range_within(2, UINT64_MAX, 10));
  EXPECT_EQ(align_up(9, 8), 16u);
  EXPECT_EQ(align_up(16, 8), 16u);
}

TEST(StatusOr, CarriesValueOrError) {
  StatusOr<int> v = 5;
  ASSERT_TRUE(v.ok());
  EXPECT_EQ(*v, 5);
  StatusOr<int> e = FormatError("bad");
  ASSERT_FALSE(e.ok());
  EXPECT_EQ(e.status().code(), ErrorCode::kFormatError);
  EXPECT_EQ(e.status().to_string(), "format error: bad");
  EXPECT_EQ(e.status().with_context("f.slf").message(), "f.slf: bad");
}

TEST(Parallel, EveryIndexOnceWhateverTheThreadCount) {
  for (int threads : {1, 2, 5}) {
    std::vector<std::atomic<int>> hits(1000);
    parallel_for(0, 1000, [&](int64_t i) { hits[i].fetch_add(1); }, threads);
    for (auto& h : hits) ASSERT_EQ(h.load(), 1);
  }
}

TEST(AtomicFile, UncommittedLeavesNothing) {
  auto dir = std::filesystem::temp_directory_path() / "slf_core_test";
  std::filesystem::create_directories(dir);
  auto path = (dir / "a.bin").string();
  std::filesystem::remove(path);
  {
    auto f = AtomicFile::Create(path);
    ASSERT_TRUE(f.ok());
    ASSERT_TRUE((*f)->write("abc", 3).ok());
  }
  EXPECT_FALSE(std::filesystem::exists(path));
  for (auto& e : std::filesystem::directory_iterator(dir)) ADD_FAILURE() << "left behind: " << e.path();
  ASSERT_TRUE(write_file_atomic(path, "hello", 5).ok());
  for (auto mode : {RandomAccessFile::Mode::kPread, RandomAccessFile::Mode::kMmap}) {
    auto r = RandomAccessFile::Open(path, mode);
    ASSERT_TRUE(r.ok());
    char buf[5];
    ASSERT_TRUE((*r)->read(0, 5, buf).ok());
    EXPECT_EQ(std::memcmp(buf, "hello", 5), 0);
    EXPECT_EQ((*r)->read(3, 5, buf).code(), ErrorCode::kTruncated);
  }
  auto big = read_file(path, 4);
  EXPECT_EQ(big.status().code(), ErrorCode::kLimitExceeded);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace slf

namespace slf {
namespace {

TEST(Parallel, NestedLoopsRunSeriallyInside) {
  std::atomic<int> max_concurrent{0}, current{0};
  std::vector<std::atomic<int>> hits(4 * 50);
  parallel_for(0, 4, [&](int64_t outer) {
    parallel_for(0, 50, [&](int64_t inner) {
      int c = current.fetch_add(1) + 1;
      int m = max_concurrent.load();
      while (c > m && !max_concurrent.compare_exchange_weak(m, c)) {}
      hits[outer * 50 + inner].fetch_add(1);
      current.fetch_sub(1);
    }, 4);
  }, 2);
  for (auto& h : hits) ASSERT_EQ(h.load(), 1);
  EXPECT_LE(max_concurrent.load(), 2);
}

}  // namespace
}  // namespace slf

// A job is refused with both numbers when it cannot fit; what fits passes.
TEST(Memory, BudgetRefusesWhatCannotFit) {
  const slf::MemoryBudget budget = slf::memory_budget();
  EXPECT_GT(budget.bytes, uint64_t(1) << 20);
  EXPECT_FALSE(budget.limit.empty());
  EXPECT_TRUE(slf::check_memory("a small job", 4096).ok());
  const slf::Status s = slf::check_memory("a huge job", UINT64_MAX);
  EXPECT_EQ(s.code(), slf::ErrorCode::kLimitExceeded);
  EXPECT_NE(s.message().find("a huge job needs more than 16 EiB of memory, more than the "), std::string::npos)
      << s.message();
  EXPECT_EQ(slf::format_bytes(uint64_t(17) << 29), "8.5 GiB");
  EXPECT_EQ(slf::format_bytes(uint64_t(3) << 20), "3.0 MiB");
  EXPECT_EQ(slf::format_bytes(12), "12 bytes");
}
