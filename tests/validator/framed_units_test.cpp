// Framed unit data (spec/slf.md section 8.1, format 1.1): the writer's framed files validate
// clean, read exactly as the one-frame file of the same units, and a damaged frame fails only
// the units it holds (each frame is verified, and decoded, alone).
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <unistd.h>

#include "format/core/bytes.h"
#include "slf/advanced.h"
#include "slf/field.h"
#include "tests/validator/corpus.h"
#include "validator/validator.h"

namespace slf {
namespace {

using corpus::Bytes;

std::string write_temp(const Bytes& b, const std::string& stem) {
  const auto p = std::filesystem::temp_directory_path() / (stem + "_" + std::to_string(getpid()) + ".slf");
  std::FILE* f = std::fopen(p.c_str(), "wb");
  EXPECT_TRUE(f);
  EXPECT_EQ(std::fwrite(b.data(), 1, b.size(), f), b.size());
  std::fclose(f);
  return p.string();
}

std::vector<std::vector<uint8_t>> all_units(const std::string& path, OpenMode mode) {
  OpenOptions options;
  options.mode = mode;
  auto field = Field::Open(path, options);
  EXPECT_TRUE(field.ok()) << field.status().to_string();
  std::vector<std::vector<uint8_t>> out;
  for (uint64_t u = 0; u < (*field)->description().unit_count; ++u) {
    auto img = slf::advanced::decode_unit(**field, u);
    EXPECT_TRUE(img.ok()) << img.status().to_string();
    out.push_back(img->pixels);
  }
  return out;
}

TEST(FramedUnits, ValidateCleanAndReadAsOneFrame) {
  auto one = corpus::make_base_file();
  ASSERT_TRUE(one.ok());
  const std::string one_path = write_temp(*one, "slf_frames_one");
  for (auto [zstd, per] : {std::pair{false, 1u}, {false, 2u}, {true, 1u}, {true, 3u}}) {
    auto framed = corpus::make_base_file({.zstd_units = zstd, .unit_frame_units = per});
    ASSERT_TRUE(framed.ok());
    EXPECT_EQ(load_u16le(&(*framed)[10]), 1) << "framed files are version 1.1";
    EXPECT_EQ(load_u64le(&(*framed)[16]), 1u) << "required feature bit 0";
    const validator::Report r = validator::validate_bytes(*framed);
    EXPECT_TRUE(r.issues.empty()) << "zstd " << zstd << ", " << per << " units per frame: " << r.issues.size()
                                  << " issues, first: " << (r.issues.empty() ? "" : r.issues[0].message);
    const std::string path = write_temp(*framed, "slf_frames_framed");
    for (OpenMode mode : {OpenMode::kMmap, OpenMode::kPread})
      EXPECT_EQ(all_units(path, mode), all_units(one_path, OpenMode::kMmap)) << "zstd " << zstd << ", " << per;
    std::filesystem::remove(path);
  }
  std::filesystem::remove(one_path);
}

TEST(FramedUnits, DamagedFrameFailsOnlyItsUnits) {
  // Three units in frames of one: damage frame 1 (unit 1), keep the chunk CRC right.
  auto framed = corpus::make_base_file({.zstd_units = true, .unit_frame_units = 1});
  ASSERT_TRUE(framed.ok());
  corpus::RawFile f = corpus::split(*framed);
  const Bytes& ufrm = f.content("UFRM");
  const uint64_t frame1 = load_u64le(&ufrm[8 + 16]);
  f.content("UDAT")[size_t(frame1 + 5)] ^= 0x40;
  const std::string path = write_temp(corpus::build(f), "slf_frames_damaged");
  for (OpenMode mode : {OpenMode::kMmap, OpenMode::kPread}) {
    OpenOptions options;
    options.mode = mode;
    auto field = Field::Open(path, options);
    ASSERT_TRUE(field.ok()) << field.status().to_string();
    EXPECT_TRUE(slf::advanced::decode_unit(**field, 0).ok());
    EXPECT_TRUE(slf::advanced::decode_unit(**field, 2).ok());
    auto bad = slf::advanced::decode_unit(**field, 1);
    ASSERT_FALSE(bad.ok());
    EXPECT_EQ(bad.status().code(), ErrorCode::kChecksumMismatch) << bad.status().to_string();
    EXPECT_NE(bad.status().message().find("frame 1"), std::string::npos) << bad.status().message();
  }
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace slf
