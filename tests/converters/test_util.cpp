#include "tests/converters/test_util.h"

#include <atomic>
#include <fstream>
#include <random>

#include <unistd.h>

#include "converters/inputs.h"
#include "converters/slab_geometry.h"

namespace slf::testing {

TempDir::TempDir() {
  static std::atomic<int> counter{0};
  path_ = std::filesystem::temp_directory_path() /
          ("slf_conv_" + std::to_string(getpid()) + "_" + std::to_string(counter++));
  std::filesystem::remove_all(path_);
  std::filesystem::create_directories(path_);
}

TempDir::~TempDir() {
  std::error_code ec;
  std::filesystem::remove_all(path_, ec);
}

void write_text(const std::string& path, const std::string& text) {
  std::ofstream(path, std::ios::binary) << text;
}

SlabQuad quad(const glm::dvec3& c0, const glm::dvec3& c1, const glm::dvec3& c2, const glm::dvec3& c3, double w) {
  SlabQuad q;
  const glm::dvec3* c[4] = {&c0, &c1, &c2, &c3};
  const double st[4][2] = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  for (int i = 0; i < 4; ++i) q[i] = SlabCorner{c[i]->x, c[i]->y, c[i]->z, w, st[i][0], st[i][1]};
  return q;
}

LightSlab synthetic_slab(const SlabDescription& d, const SlabConventions& conv, SampleStorage storage,
                         const std::function<glm::vec4(const glm::dvec3&, const glm::dvec3&)>& colour) {
  auto slab = LightSlab::Create(d, storage);
  auto geom = SlabGeometry::Create(d, conv);
  for (int u = 0; u < d.nu; ++u)
    for (int v = 0; v < d.nv; ++v)
      for (int t = 0; t < d.nt; ++t)
        for (int s = 0; s < d.ns; ++s) {
          Ray r = geom->sample_ray(u, v, s, t, d.nu, d.nv, d.ns, d.nt);
          glm::vec4 c = colour(r.origin, r.direction);
          float px[4] = {c.r, c.g, c.b, c.a};
          slab->set_sample(u, v, s, t, px);
        }
  return std::move(*slab);
}

std::shared_ptr<LightPack> synthetic_cube(
    int cameras, int pixels, SlabFormat format,
    const std::function<glm::vec4(const glm::dvec3& origin, const glm::dvec3& dir)>& colour,
    const std::function<void(LightSlab&, int)>& edit) {
  auto pack = std::make_shared<LightPack>();
  int id = 0;
  for (const char* face : {"+x", "-x", "+y", "-y", "+z", "-z"}) {
    SlabDescription d = cube_face_slab(face, id, glm::dvec3(0.0), 1.0, 3.0, 3.0);
    d.basename = std::string("face") + std::to_string(id);
    d.nu = d.nv = cameras;
    d.ns = d.nt = pixels;
    d.format = format;
    LightSlab slab = synthetic_slab(d, pack->conventions, SampleStorage::kF32, colour);
    if (edit) edit(slab, id);
    pack->slabs.push_back(std::move(slab));
    ++id;
  }
  return pack;
}

}  // namespace slf::testing
