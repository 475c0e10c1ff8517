// .lif: round trips through the writer, a hand-made VQ file, and hostile headers.
#include <gtest/gtest.h>

#include <fstream>

#include "converters/lif.h"
#include "format/core/bytes.h"
#include "format/core/file_io.h"
#include "tests/converters/test_util.h"

namespace slf {
namespace {

using testing::quad;
using testing::TempDir;

SlabDescription lif_slab(int id, SlabFormat f, int nuv, int nst) {
  SlabDescription d;
  d.id = id;
  d.basename = "s";
  d.uv = quad({-4, -4, 6}, {4, -4, 6}, {4, 4, 6}, {-4, 4, 6});
  d.st = quad({-1, -1, 0}, {1, -1, 0}, {1, 1, 0}, {-1, 1, 0});
  d.nu = d.nv = nuv;
  d.ns = nst;
  d.nt = nst + 2;
  d.format = f;
  return d;
}

LightPack pack_of(std::vector<SlabDescription> ds) {
  LightPack pack;
  for (const auto& d : ds) {
    auto slab = LightSlab::Create(d, SampleStorage::kU8);
    for (int u = 0; u < d.nu; ++u)
      for (int v = 0; v < d.nv; ++v)
        for (int t = 0; t < d.nt; ++t)
          for (int s = 0; s < d.ns; ++s) {
            float px[4] = {u * 0.25f, v * 0.1f, s / 16.0f, (t * 7 % 11) / 11.0f};
            slab->set_sample(u, v, s, t, px);
          }
    pack.slabs.push_back(std::move(*slab));
  }
  return pack;
}

void expect_equal(const LightPack& a, const LightPack& b) {
  ASSERT_EQ(a.slabs.size(), b.slabs.size());
  for (size_t i = 0; i < a.slabs.size(); ++i) {
    const auto& d = a.slabs[i].description();
    const auto& e = b.slabs[i].description();
    ASSERT_EQ(d.id, e.id);
    ASSERT_EQ(d.nu, e.nu);
    ASSERT_EQ(d.nt, e.nt);
    ASSERT_EQ(d.format, e.format);
    EXPECT_EQ(d.st[2].x, e.st[2].x);
    for (int u = 0; u < d.nu; ++u)
      for (int v = 0; v < d.nv; ++v)
        for (int t = 0; t < d.nt; ++t)
          for (int s = 0; s < d.ns; ++s)
            for (int c = 0; c < d.channels(); ++c)
              ASSERT_EQ(a.slabs[i].sample(u, v, s, t, c), b.slabs[i].sample(u, v, s, t, c));
  }
}

TEST(Lif, WriteThenReadRoundTrips) {
  TempDir dir;
  LightPack pack = pack_of({lif_slab(0, SlabFormat::kRgb, 3, 8), lif_slab(4, SlabFormat::kRgba, 2, 4)});
  for (auto order : {LifSampleOrder::kTFastest, LifSampleOrder::kSFastest}) {
    LifWriteOptions w;
    w.order = order;
    ASSERT_TRUE(write_lif(dir.file("a.lif"), pack, w).ok());
    LifReadOptions r;
    r.order = order;
    auto back = read_lif(dir.file("a.lif"), r);
    ASSERT_TRUE(back.ok()) << back.status().to_string();
    expect_equal(pack, *back);
  }
  // The header is padded to the fixed size and the data starts after its NUL.
  auto bytes = read_file(dir.file("a.lif"), 1 << 20);
  ASSERT_TRUE(bytes.ok());
  EXPECT_EQ((*bytes)[4095], 0);
  EXPECT_EQ(std::string(bytes->begin(), bytes->begin() + 7), "LIF1.0\n");
  LifWriteOptions tiny;
  tiny.header_bytes = 64;
  EXPECT_EQ(write_lif(dir.file("b.lif"), pack, tiny).code(), ErrorCode::kInvalidArgument);
}

// A VQ file as the original library lays it out: 2x2x2x2 tiles, 3 codewords, int16 indices.
std::string vq_header(uint64_t index_size, uint64_t book_size, const char* tiles = "3", const char* index_type = "int16") {
  std::string h = "LIF1.0\ndatasize " + std::to_string(index_size + book_size) + "\n\nbgnlightfield 1\n";
  h += "\tbgnsegment slab 0\n\t\tcompression vq 0\n\t\tformat index\n\t\tbgnchannel index    # vq codebook indices\n";
  h += std::string("\t\t\ttype ") + index_type + "\n\t\t\toffset 0\n\t\t\tsize " + std::to_string(index_size) + "\n\t\tendchannel\n";
  h += "\t\tsamples_uv 2 4\n\t\tsamples_st 4 2\n";
  h += "\t\tgeometry_uv -4 -4 6 1 0 0\n\t\t            4 -4 6 1 1 0\n\t\t 4 4 6 1 1 1\n\t\t -4 4 6 1 0 1\n";
  h += "\t\tgeometry_st -1 -1 0 1 0 0  1 -1 0 1 1 0  1 1 0 1 1 1  -1 1 0 1 0 1\n";
  h += "\tendsegment # 0\n\tbgnsegment vq 0\n\t\tformat rgb\n\t\tbgnchannel rgb\n\t\t\ttype int8x3\n";
  h += "\t\t\toffset " + std::to_string(index_size) + "\n\t\t\tsize " + std::to_string(book_size) + "\n\t\tendchannel\n";
  h += std::string("\t\ttiles ") + tiles + "\n\t\ttilesize 2 2 2 2\n\tendsegment # 0\nendlightfield # 1\nendheader\n";
  h.resize(2000, ' ');
  h.push_back('\0');
  return h;
}

std::vector<uint8_t> vq_data(uint16_t bad_index = 0) {
  // Index order: u-blocks, v-blocks, s-blocks, t-blocks (1 x 2 x 2 x 1 = 4 indices).
  std::vector<uint8_t> d;
  for (uint16_t i : {uint16_t(0), uint16_t(1), uint16_t(2), bad_index ? bad_index : uint16_t(1)}) {
    d.push_back(uint8_t(i));
    d.push_back(uint8_t(i >> 8));
  }
  // Codeword k, sample (du, dv, ds, dt) with t fastest: colour (k*80, 16*sample, 7).
  for (int k = 0; k < 3; ++k)
    for (int w = 0; w < 16; ++w) {
      d.push_back(uint8_t(k * 80));
      d.push_back(uint8_t(16 * w));
      d.push_back(7);
    }
  return d;
}

void write_bytes(const std::string& path, const std::string& head, const std::vector<uint8_t>& data) {
  std::ofstream f(path, std::ios::binary);
  f.write(head.data(), std::streamsize(head.size()));
  f.write(reinterpret_cast<const char*>(data.data()), std::streamsize(data.size()));
}

TEST(Lif, ReadsVqSlabs) {
  TempDir dir;
  write_bytes(dir.file("vq.lif"), vq_header(8, 144), vq_data());
  auto pack = read_lif(dir.file("vq.lif"));
  ASSERT_TRUE(pack.ok()) << pack.status().to_string();
  ASSERT_EQ(pack->slabs.size(), 1u);
  const LightSlab& s = pack->slabs[0];
  EXPECT_EQ(s.description().nv, 4);
  // Sample (u=1, v=3, s=2, t=1): u-block 0, v-block 1, s-block 1, t-block 0 -> index 3 ->
  // codeword 1; within the tile (du=1, dv=1, ds=0, dt=1) -> sample 8 + 4 + 0 + 1 = 13.
  EXPECT_FLOAT_EQ(s.sample(1, 3, 2, 1, 0), 80 / 255.0f);
  EXPECT_FLOAT_EQ(s.sample(1, 3, 2, 1, 1), 16 * 13 / 255.0f);
  // (0, 0, 0, 0): index 0, codeword 0, sample 0.
  EXPECT_FLOAT_EQ(s.sample(0, 0, 0, 0, 0), 0.0f);
  // (0, 2, 1, 0): v-block 1, s-block 0 -> index 2 -> codeword 2, sample (0,0,1,0) = 2.
  EXPECT_FLOAT_EQ(s.sample(0, 2, 1, 0, 0), 160 / 255.0f);
  EXPECT_FLOAT_EQ(s.sample(0, 2, 1, 0, 1), 32 / 255.0f);
}

std::string lif_error(const std::string& head, const std::vector<uint8_t>& data) {
  TempDir dir;
  write_bytes(dir.file("x.lif"), head, data);
  auto r = read_lif(dir.file("x.lif"));
  EXPECT_FALSE(r.ok());
  return r.ok() ? "" : r.status().message();
}

TEST(Lif, HostileFilesGiveClearErrors) {
  EXPECT_NE(lif_error(vq_header(8, 144), vq_data(3)).find("VQ index 3 at data offset 6 is not below tiles 3"),
            std::string::npos);
  EXPECT_NE(lif_error(vq_header(8, 144, "4"), vq_data()).find("bgnchannel: size 144 != tiles"), std::string::npos);
  EXPECT_NE(lif_error(vq_header(8, 144, "3", "float"), vq_data()).find("type: index channels are"), std::string::npos);
  auto truncated = vq_data();
  truncated.resize(100);
  EXPECT_NE(lif_error(vq_header(8, 144), truncated).find("runs past the end of the file"), std::string::npos);
  std::string no_nul = vq_header(8, 144);
  no_nul.pop_back();
  EXPECT_NE(lif_error(no_nul, {}).find("no NUL byte"), std::string::npos);
  EXPECT_NE(lif_error(std::string("LIF2.0\n") + '\0', {}).find("line 1: expected the signature \"LIF1.0\""),
            std::string::npos);
  EXPECT_NE(lif_error(std::string("LIF1.0\ndatasize 0\nendheader\n") + '\0', {}).find("no slab segment"), std::string::npos);
  EXPECT_NE(lif_error(std::string("LIF1.0\ndatasize -4\nendheader\n") + '\0', {}).find("line 2: datasize"), std::string::npos);
  EXPECT_NE(lif_error(std::string("LIF1.0\nbgnsegment slab 0\n") + '\0', {}).find("outside bgnlightfield"), std::string::npos);
  EXPECT_NE(lif_error(std::string("LIF1.0\ndatasize 0\n") + '\0', {}).find("no endheader"), std::string::npos);
  std::string bad_geometry = vq_header(8, 144);
  bad_geometry.replace(bad_geometry.find("geometry_st -1 -1 0"), 19, "geometry_st -1 -1 5");
  EXPECT_NE(lif_error(bad_geometry, vq_data()).find("SLAB_ST: corners are not coplanar"), std::string::npos);
  std::string offset = vq_header(8, 144);
  offset.replace(offset.find("offset 8"), 8, "offset 9");
  EXPECT_NE(lif_error(offset, vq_data()).find("exceeds datasize"), std::string::npos);
  EXPECT_NE(lif_error(std::string("\x1f\x8b\x08", 3), {}).find("gzip"), std::string::npos);
}

TEST(Lif, EmptyFileIsAFormatErrorNamingIt) {
  // Found by fuzz_lif: an empty file once reached memchr with a null pointer.
  TempDir dir;
  write_bytes(dir.file("empty.lif"), "", {});
  auto r = read_lif(dir.file("empty.lif"));
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), ErrorCode::kFormatError);
  EXPECT_NE(r.status().message().find("empty.lif"), std::string::npos) << r.status().message();
}

}  // namespace
}  // namespace slf
