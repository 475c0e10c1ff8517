// The analytic InnerSphere as a converter input (a RadianceSource), so tests and benchmarks can
// turn it into a real .slf with build_field and compare the file with the in-memory field.
#pragma once

#include "format/rays/radiance_source.h"
#include "viewer/function_colour_source.h"

namespace slf {

class InnerSphereSource final : public RadianceSource {
 public:
  void sample(std::span<const Ray> rays, std::span<RaySample> out) const override {
    for (size_t i = 0; i < rays.size(); ++i) {
      const auto c = object_.colour(rays[i].origin, rays[i].direction);
      out[i] = {c[0] / 255.f, c[1] / 255.f, c[2] / 255.f, c[3] / 255.f, c[3] > 0, c[3] > 0 ? 0 : -1};
    }
  }
  bool bounds(glm::dvec3& lo, glm::dvec3& hi) const override {
    lo = object_.centre - glm::dvec3(object_.radius);
    hi = object_.centre + glm::dvec3(object_.radius);
    return true;
  }

 private:
  InnerSphere object_;
};

}  // namespace slf
