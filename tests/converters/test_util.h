// Helpers for the converter tests: temporary folders and synthetic slabs.
#pragma once

#include <filesystem>
#include <functional>
#include <memory>
#include <string>

#include <glm/vec3.hpp>
#include <glm/vec4.hpp>

#include "converters/lightpack.h"

namespace slf::testing {

// A fresh folder under the system temp directory, removed by the destructor.
class TempDir {
 public:
  TempDir();
  ~TempDir();
  const std::filesystem::path& path() const { return path_; }
  std::string file(const std::string& name) const { return (path_ / name).string(); }

 private:
  std::filesystem::path path_;
};

void write_text(const std::string& path, const std::string& text);

// A corner list helper: four (x, y, z, w) corners with the usual texture coordinates
// (0,0) (1,0) (1,1) (0,1).
SlabQuad quad(const glm::dvec3& c0, const glm::dvec3& c1, const glm::dvec3& c2, const glm::dvec3& c3, double w = 1);

// A slab whose every sample is colour(ray) of its sample ray (conventions as given).
LightSlab synthetic_slab(const SlabDescription& d, const SlabConventions& conv, SampleStorage storage,
                         const std::function<glm::vec4(const glm::dvec3& origin, const glm::dvec3& dir)>& colour);

// A lumigraph cube around the origin (st quads of half size 1, cameras at distance 3 on uv
// quads of half size 3), every sample colour(ray) as synthetic_slab makes it, float storage;
// edit(slab, id) may change a slab before it is added.
std::shared_ptr<LightPack> synthetic_cube(
    int cameras, int pixels, SlabFormat format,
    const std::function<glm::vec4(const glm::dvec3& origin, const glm::dvec3& dir)>& colour,
    const std::function<void(LightSlab&, int)>& edit = nullptr);

}  // namespace slf::testing
