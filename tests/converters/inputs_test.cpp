// JSON cubes and slab sets, HCI and gantry folders, and input detection.
#include <gtest/gtest.h>

#include <filesystem>

#include "converters/inputs.h"
#include "tests/converters/test_util.h"

namespace slf {
namespace {

using testing::TempDir;

Image flat(int w, int h, float r) {
  Image img;
  img.width = w;
  img.height = h;
  img.channels = 3;
  img.data.assign(size_t(w) * h * 3, r);
  return img;
}

TEST(Inputs, JsonCubeMakesSixFaceSlabs) {
  TempDir dir;
  testing::write_text(dir.file("c.json"), R"({"cube": {"half_size": 1, "uv_distance": 4, "samples_uv": [2, 2],
      "samples_st": [4, 4], "basename": "f/{face}"}, "conventions": {"rows": "bottom-first"}})");
  SlabConventions conv;
  std::string root;
  auto slabs = parse_slab_json(dir.file("c.json"), &conv, &root);
  ASSERT_TRUE(slabs.ok()) << slabs.status().to_string();
  ASSERT_EQ(slabs->size(), 6u);
  EXPECT_EQ((*slabs)[0].basename, "f/px");
  EXPECT_EQ(conv.rows, RowOrder::kBottomFirst);
  // +z face: st on z = 1, s along +x, t along +y; uv on z = 4.
  const SlabDescription& pz = (*slabs)[4];
  EXPECT_EQ(pz.basename, "f/pz");
  EXPECT_DOUBLE_EQ(pz.st[0].z, 1);
  EXPECT_DOUBLE_EQ(pz.st[1].x - pz.st[0].x, 2);
  EXPECT_DOUBLE_EQ(pz.st[3].y - pz.st[0].y, 2);
  EXPECT_DOUBLE_EQ(pz.uv[0].z, 4);
  // Images: loaded like a .lid's.
  LightPack pack;
  for (const auto& d : *slabs) {
    auto slab = LightSlab::Create(d, SampleStorage::kU8);
    pack.slabs.push_back(std::move(*slab));
  }
  ASSERT_TRUE(write_lid(dir.file("c.lid"), pack).ok());
  InputOptions in;
  auto loaded = load_input(dir.file("c.json"), in);
  ASSERT_TRUE(loaded.ok()) << loaded.status().to_string();
  EXPECT_EQ(loaded->slabs.size(), 6u);
  EXPECT_EQ(*detect_input(dir.file("c.json")), InputKind::kJson);
  EXPECT_EQ(*detect_input(dir.file("c.lid")), InputKind::kLid);
}

TEST(Inputs, JsonErrorsNameThePointer) {
  TempDir dir;
  SlabConventions conv;
  std::string root;
  auto err = [&](const std::string& text) {
    testing::write_text(dir.file("e.json"), text);
    auto r = parse_slab_json(dir.file("e.json"), &conv, &root);
    EXPECT_FALSE(r.ok());
    return r.ok() ? std::string() : r.status().message();
  };
  EXPECT_NE(err(R"({"cube": {"half_size": 1, "uv_distance": 4, "samples_uv": [2, 0], "samples_st": [4, 4]}})")
                .find("/cube/samples_uv/1: expected an integer"), std::string::npos);
  EXPECT_NE(err(R"({"cube": {"half_size": 1, "uv_distance": 0.5, "samples_uv": [2, 2], "samples_st": [4, 4]}})")
                .find("/cube/uv_distance: must exceed half_size"), std::string::npos);
  EXPECT_NE(err(R"({"cube": {"half_size": 1, "uv_distance": 4, "samples_uv": [2, 2], "samples_st": [4, 4], "faces": ["+w"]}})")
                .find("/cube/faces/0"), std::string::npos);
  EXPECT_NE(err(R"({"slabs": [{"basename": "a", "uv": [[0,0,0,1,0,0]], "st": [], "samples_uv": [1,1], "samples_st": [1,1]}]})")
                .find("/slabs/0/uv: expected 4 corners"), std::string::npos);
  EXPECT_NE(err(R"({"conventions": {"uv": "middle"}, "slabs": []})").find("/conventions/uv: expected one of"),
            std::string::npos);
  EXPECT_NE(err("{\"cube\": ").find("invalid JSON at byte"), std::string::npos);
  EXPECT_NE(err("{}").find("no \"cube\" and no \"slabs\""), std::string::npos);
}

TEST(Inputs, HciFolder) {
  TempDir dir;
  testing::write_text(dir.file("parameters.cfg"),
                      "[intrinsics]\nfocal_length_mm = 100\nimage_resolution_x_px = 8\nimage_resolution_y_px = 4\n"
                      "sensor_size_mm = 35\nfstop = 100\n[extrinsics]\nnum_cams_x = 3\nnum_cams_y = 2\n"
                      "baseline_mm = 60\nfocus_distance_m = 2  ; metres\n[meta]\ndisp_min = -1\n");
  for (int i = 0; i < 6; ++i) {
    char name[32];
    std::snprintf(name, sizeof name, "input_Cam%03d.png", i);
    ASSERT_TRUE(write_image(dir.file(name), flat(8, 4, i / 10.0f)).ok());
  }
  EXPECT_EQ(*detect_input(dir.path().string()), InputKind::kHci);
  auto pack = load_hci(dir.path().string());
  ASSERT_TRUE(pack.ok()) << pack.status().to_string();
  const LightSlab& s = pack->slabs[0];
  EXPECT_EQ(s.description().nu, 3);
  EXPECT_EQ(s.description().nv, 2);
  EXPECT_NEAR(s.description().uv[1].x, 0.06, 1e-12);          // outer camera: one baseline right
  EXPECT_NEAR(s.description().st[1].x, 0.5 * 0.35 * 2, 1e-12);  // half of 35/100 * 2 m
  EXPECT_NEAR(s.description().st[2].y, 0.5 * 0.35 * 2 * 0.5, 1e-12);
  EXPECT_DOUBLE_EQ(s.description().st[0].z, -2);
  // Camera 0 is the top-left one: u = 0, v = top (1).
  EXPECT_NEAR(s.sample(0, 1, 0, 0, 0), 0.0, 1e-6);
  EXPECT_NEAR(s.sample(2, 0, 0, 0, 0), to_u8(0.5f) / 255.0f, 1e-6);
  HciOptions up;
  up.rows_downward = false;
  auto flipped = load_hci(dir.path().string(), up);
  ASSERT_TRUE(flipped.ok());
  EXPECT_NEAR(flipped->slabs[0].sample(2, 1, 0, 0, 0), to_u8(0.5f) / 255.0f, 1e-6);
  std::filesystem::remove(dir.file("input_Cam004.png"));
  auto missing = load_hci(dir.path().string());
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.status().message().find("input_Cam004.png"), std::string::npos);
  testing::write_text(dir.file("parameters.cfg"), "[intrinsics]\nfocal_length_mm = abc\n");
  EXPECT_NE(load_hci(dir.path().string()).status().message().find("focal_length_mm: expected a number"),
            std::string::npos);
}

TEST(Inputs, GantryFolder) {
  TempDir dir;
  // 2 rows x 3 columns; X grows with the column, Y with the row; the second row has no
  // trailing underscore.
  for (int r = 0; r < 2; ++r)
    for (int c = 0; c < 3; ++c) {
      char name[64];
      std::snprintf(name, sizeof name, r ? "out_%02d_%02d_%.1f_%.1f.png" : "out_%02d_%02d_%.1f_%.1f_.png", r, c,
                    r * 5.0, c * 2.0 - 2.0);
      ASSERT_TRUE(write_image(dir.file(name), flat(6, 3, (r * 3 + c) / 10.0f)).ok());
    }
  EXPECT_EQ(*detect_input(dir.path().string()), InputKind::kGantry);
  GantryOptions o;
  EXPECT_FALSE(load_gantry(dir.path().string(), o).ok());  // the plane is required
  o.plane_distance = 10;
  o.plane_width = 4;
  o.scale = 0.5;
  auto pack = load_gantry(dir.path().string(), o);
  ASSERT_TRUE(pack.ok()) << pack.status().to_string();
  const auto& d = pack->slabs[0].description();
  EXPECT_EQ(d.nu, 3);
  EXPECT_EQ(d.nv, 2);
  EXPECT_DOUBLE_EQ(d.uv[0].x, -1.0);
  EXPECT_DOUBLE_EQ(d.uv[2].y, 2.5);
  EXPECT_DOUBLE_EQ(d.st[0].z, -10);
  EXPECT_DOUBLE_EQ(d.st[2].y - d.st[0].y, 2.0);  // 4 * 3 / 6
  EXPECT_NEAR(pack->slabs[0].sample(2, 1, 0, 0, 0), to_u8(0.5f) / 255.0f, 1e-6);
  // Y pointing down: the rows swap in v.
  o.flip_y = true;
  auto flipped = load_gantry(dir.path().string(), o);
  ASSERT_TRUE(flipped.ok());
  EXPECT_NEAR(flipped->slabs[0].sample(2, 0, 0, 0, 0), to_u8(0.5f) / 255.0f, 1e-6);
  // Lawnmower: row 1 was shot right to left, so its CC counts backwards against X.
  TempDir mow;
  for (int r = 0; r < 2; ++r)
    for (int c = 0; c < 3; ++c) {
      char name[64];
      int cc = r == 1 ? 2 - c : c;
      std::snprintf(name, sizeof name, "out_%02d_%02d_%.1f_%.1f_.png", r, cc, r * 5.0, c * 2.0 - 2.0);
      ASSERT_TRUE(write_image(mow.file(name), flat(6, 3, (r * 3 + c) / 10.0f)).ok());
    }
  o.flip_y = false;
  EXPECT_FALSE(load_gantry(mow.path().string(), o).ok());  // the positions contradict the grid
  o.lawnmower = true;
  auto mower = load_gantry(mow.path().string(), o);
  ASSERT_TRUE(mower.ok()) << mower.status().to_string();
  EXPECT_NEAR(mower->slabs[0].sample(2, 1, 0, 0, 0), to_u8(0.5f) / 255.0f, 1e-6);
  EXPECT_NEAR(mower->slabs[0].sample(0, 1, 0, 0, 0), to_u8(0.3f) / 255.0f, 1e-6);
}

}  // namespace
}  // namespace slf
