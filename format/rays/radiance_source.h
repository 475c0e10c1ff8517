// What every light-field source offers the converter: the colour a camera sees along a ray.
// Slabs, lumigraph cubes, camera grids and the scene renderer all implement it.
#pragma once

#include <algorithm>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include <glm/vec3.hpp>

namespace slf {

// A viewing ray: it starts at `origin` and travels along `direction` (unit length), the
// way a camera ray does. The light it measures travels the other way, towards the origin.
struct Ray {
  glm::dvec3 origin{0.0};
  glm::dvec3 direction{0.0, 0.0, 1.0};
};

// Linear colour in [0, 1]; `covered` is false where the source has no data for the ray
// (the converter then uses the background). alpha is 1 for opaque sources.
struct RaySample {
  float r = 0, g = 0, b = 0, a = 0;
  bool covered = false;
  int source = -1;  // which slab/part produced it (coverage statistics); -1 if none
};

// Directions cast from many origins (the converter casts the same directional sphere from
// every vertex): a source may keep what depends on the directions alone here.
class DirectionSet {
 public:
  explicit DirectionSet(std::vector<glm::dvec3> directions) : directions_(std::move(directions)) {}
  virtual ~DirectionSet() = default;
  const std::vector<glm::dvec3>& directions() const { return directions_; }

 private:
  std::vector<glm::dvec3> directions_;
};

class RadianceSource {
 public:
  virtual ~RadianceSource() = default;
  // Fills out[i] for rays[i]. Must be thread-safe (called concurrently on distinct spans).
  virtual void sample(std::span<const Ray> rays, std::span<RaySample> out) const = 0;
  // For sample_directions(); the default keeps only the directions.
  virtual std::unique_ptr<const DirectionSet> prepare_directions(std::span<const glm::dvec3> directions) const {
    return std::make_unique<DirectionSet>(std::vector<glm::dvec3>(directions.begin(), directions.end()));
  }
  // out[i] (i < the set's size) = what sample() gives for Ray{origin, set.directions()[i]},
  // bit for bit; `set` comes from this source's prepare_directions(). Thread-safe as sample().
  virtual void sample_directions(const glm::dvec3& origin, const DirectionSet& set, std::span<RaySample> out) const {
    const std::vector<glm::dvec3>& d = set.directions();
    std::vector<Ray> rays(std::min(d.size(), out.size()));
    for (size_t i = 0; i < rays.size(); ++i) rays[i] = Ray{origin, d[i]};
    sample(rays, out.first(rays.size()));
  }
  // Names of the parts that `RaySample::source` indexes (e.g. one per slab).
  virtual std::vector<std::string> part_names() const { return {"source"}; }
  // An axis-aligned box that bounds the object the source shows, if known (for deriving
  // the positional sphere); returns false if unknown.
  virtual bool bounds(glm::dvec3& lo, glm::dvec3& hi) const { (void)lo; (void)hi; return false; }
};

}  // namespace slf
