// What a conversion samples and where its sphere sits: the positional sphere fitted to the
// object's visual hull (or the st quads' box), and rays resampled through a depth proxy (or
// quadrilinearly). `slf convert`, the demo and the fidelity benchmark all go through here,
// so they make the same choices (spec/converters.md, sections 3 to 5).
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "converters/depth/depth_source.h"
#include "converters/depth/proxy_refine.h"
#include "converters/depth/volume_fit.h"
#include "converters/depth/visual_hull.h"
#include "converters/slab_source.h"
#include "format/container/proxy.h"

namespace slf {

enum class FitMode : uint8_t {
  kAuto,        // silhouette when the source has a background (alpha, a colour given or detected)
  kBox,         // the box of the st quads (the first wave's rule)
  kSilhouette,  // silhouette, or fail
};
enum class ResampleMode : uint8_t {
  kAuto,          // volume for a translucent object, else depth when there is a proxy (a fitted
                  // hull or a given mesh), else quadrilinear
  kQuadrilinear,  // (u, v, s, t) interpolation: every surface assumed on the st plane
  kDepth,         // through the proxy (ULR blending), quadrilinear where a ray misses it
  kVolume,        // through an emission-absorption volume fitted inside the proxy, depth where a
                  // ray misses it
};

// Depth resampling as slf convert does it: 16 photo-consistency depths per ray, over the
// ray's chord through a carved hull (which only bounds the object) or just behind a given
// proxy (spec/converters.md section 4).
inline DepthResampleOptions conversion_depth_defaults() {
  DepthResampleOptions d;
  d.refine_steps = 16;
  return d;
}

struct ConversionOptions {
  FitMode fit = FitMode::kAuto;
  ResampleMode resample = ResampleMode::kAuto;
  SilhouetteOptions silhouette;
  DepthResampleOptions depth = conversion_depth_defaults();
  // The carved hull refined by photo-consistency (proxy_refine.h) as the stored proxy and
  // the resampling's; false: the hull itself.
  bool refine_proxy = true;
  ProxyRefineOptions refine;
  VolumeFitOptions volume;
  std::optional<TriangleMesh> proxy_mesh;  // --proxy: in the slabs' frame
  // Given by the user: they win over the fit.
  std::optional<glm::dvec3> centre;
  std::optional<double> radius;
};

struct PreparedConversion {
  std::shared_ptr<const RadianceSource> source;
  glm::dvec3 centre{0.0};
  double radius = 0;
  std::string fit;       // "silhouette", "box" or "given"
  std::string resample;  // "volume", "depth" or "quadrilinear"
  // The refined hull was not photo-consistent (a translucent object): auto resampling fits a
  // volume.
  bool translucent = false;
  VolumeFitStats volume;  // what the volume fit did (resolution 0 if not run)
  HullFit hull;          // what the carve found (hull.fitted false if not run or failed)
  ProxyRefineStats refine;  // what refining the hull did (vertices 0 if not run)
  std::vector<std::string> warnings;
  // The proxy as a mesh (the hull's surface or the given mesh), for the file's proxy chunk.
  std::optional<TriangleMesh> proxy;
  ProxyOrigin proxy_origin = ProxyOrigin::kUnspecified;
  // Key/value pairs that record the choices in the file's metadata.
  std::vector<std::pair<std::string, std::string>> metadata;
};

// `radius_scale` multiplies a derived (box or silhouette) radius, as BuildOptions does.
StatusOr<PreparedConversion> prepare_conversion(std::shared_ptr<const SlabSource> slabs,
                                                const ConversionOptions& options, double radius_scale = 1.0);

}  // namespace slf
