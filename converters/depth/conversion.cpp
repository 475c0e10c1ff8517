#include "converters/depth/conversion.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include <glm/geometric.hpp>

#include "converters/field_builder.h"

namespace slf {

namespace {
// The share of hull vertices that photo-consistency must move for the refined hull to be
// stored (and trusted by the viewer, spec/viewer.md section 8.1).
constexpr double kMinMovedShare = 0.5;

std::string vec_text(const glm::dvec3& v) {
  char buf[96];
  std::snprintf(buf, sizeof buf, "%.6g,%.6g,%.6g", v.x, v.y, v.z);
  return buf;
}
std::string num_text(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

// Share of the cameras' foreground-looking rays (pixels not equal to the image's corner
// colour) that miss the proxy: a proxy that does not enclose the object leaves those
// rays to quadrilinear resampling.
double proxy_miss_share(const CameraRig& rig, const VoxelGrid& proxy) {
  const LightPack& pack = rig.source().pack();
  uint64_t seen = 0, missed = 0;
  const auto& cams = rig.cameras();
  size_t stride = std::max<size_t>(1, cams.size() / 24);
  for (size_t ci = 0; ci < cams.size(); ci += stride) {
    const SourceCamera& c = cams[ci];
    const SlabDescription& d = pack.slabs[size_t(c.slab)].description();
    const SlabGeometry& g = rig.source().geometry()[size_t(c.slab)];
    float corner[4];
    rig.fetch(c, 0, 0, corner);
    for (int t = 0; t < d.nt; t += 2)
      for (int s = 0; s < d.ns; s += 2) {
        float px[4];
        rig.fetch(c, s, t, px);
        float diff = std::fabs(px[3] - corner[3]);
        for (int k = 0; k < 3; ++k) diff = std::max(diff, std::fabs(px[k] - corner[k]));
        if (diff <= 0.1f) continue;
        ++seen;
        Ray r = g.ray(g.uv_position(c.u, d.nu), g.uv_position(c.v, d.nv), g.st_coordinate(s, d.ns),
                      g.st_coordinate(t, d.nt));
        double l;
        if (!proxy.first_hit(r.origin, r.direction, 0.0, 1e300, &l)) ++missed;
      }
  }
  return seen ? double(missed) / double(seen) : 0.0;
}
bool all_rgba(const SlabSource& slabs) {
  for (const auto& s : slabs.pack().slabs)
    if (s.description().channels() != 4) return false;
  return true;
}
}  // namespace

StatusOr<PreparedConversion> prepare_conversion(std::shared_ptr<const SlabSource> slabs, const ConversionOptions& o,
                                                double radius_scale) {
  if (!slabs) return InvalidArgument("conversion: no source");
  PreparedConversion out;
  glm::dvec3 box_centre;
  double box_radius;
  SLF_RETURN_IF_ERROR(derive_sphere(*slabs, BuildOptions{}, &box_centre, &box_radius));

  const bool sphere_given = o.centre && o.radius;
  const bool depth_wanted = o.resample != ResampleMode::kQuadrilinear && !o.proxy_mesh;
  const bool carve = (o.fit != FitMode::kBox && !sphere_given) || depth_wanted;
  CameraRig rig(*slabs);
  if (carve) {
    // Search where the cameras look: the st quads' box (the object sits near the st planes
    // in every published configuration), made a cube with 5 % of margin. The box rule's
    // sphere reaches back to the cameras, where few of them see a voxel and fewer carve it.
    glm::dvec3 lo, hi;
    if (!slabs->bounds(lo, hi)) return InvalidArgument("conversion: the source has no bounds");
    const glm::dvec3 mid = (lo + hi) * 0.5;
    const double half = 0.525 * std::max({hi.x - lo.x, hi.y - lo.y, hi.z - lo.z});
    auto hull = fit_visual_hull(rig, mid - glm::dvec3(half), mid + glm::dvec3(half), o.silhouette);
    if (!hull.ok()) return hull.status();
    out.hull = std::move(*hull);
    if (!out.hull.fitted) {
      if (o.fit == FitMode::kSilhouette && !sphere_given)
        return InvalidArgument("silhouette fit failed: " + out.hull.reason);
      out.warnings.push_back("silhouette fit not used: " + out.hull.reason);
    }
  }

  const bool fitted = out.hull.fitted && o.fit != FitMode::kBox;
  out.fit = sphere_given ? "given" : fitted ? "silhouette" : "box";
  glm::dvec3 derived_centre = fitted ? out.hull.centre : box_centre;
  double derived_radius = fitted ? out.hull.radius : box_radius;
  out.centre = o.centre ? *o.centre : derived_centre;
  if (o.radius) {
    out.radius = *o.radius;
  } else {
    // A given centre away from the fitted one still encloses the fitted sphere.
    out.radius = (derived_radius + glm::length(out.centre - derived_centre)) * radius_scale;
  }
  out.metadata.emplace_back("fit", out.fit);
  out.metadata.emplace_back("sphere_centre", vec_text(out.centre));
  out.metadata.emplace_back("sphere_radius", num_text(out.radius));
  if (out.hull.fitted) {
    out.metadata.emplace_back("fit_background", out.hull.background);
    out.metadata.emplace_back("fit_cameras", std::to_string(out.hull.cameras_used) + " (" +
                                                 std::to_string(out.hull.cameras_closed) + " closed silhouettes)");
    out.metadata.emplace_back("fit_voxels_kept", std::to_string(out.hull.voxels_kept) + " of " +
                                                     std::to_string(out.hull.voxels_total));
  }

  VoxelGrid proxy;
  if (o.proxy_mesh) {
    SLF_ASSIGN_OR_RETURN(proxy, voxelise_mesh(*o.proxy_mesh, o.silhouette.proxy_resolution));
    out.proxy = *o.proxy_mesh;
    out.proxy_origin = ProxyOrigin::kUser;
  } else if (out.hull.fitted) {
    proxy = out.hull.proxy;
  }
  bool depth = o.resample == ResampleMode::kDepth || o.resample == ResampleMode::kVolume ||
               (o.resample == ResampleMode::kAuto && !proxy.empty());
  if (depth && proxy.empty())
    return InvalidArgument("depth resampling needs a proxy: the silhouette fit gave none (" + out.hull.reason +
                           ") and no --proxy mesh was given");
  if (o.resample == ResampleMode::kVolume && proxy.empty())
    return InvalidArgument("volume resampling needs a proxy: the silhouette fit gave none (" + out.hull.reason +
                           ") and no --proxy mesh was given");
  if (depth) {
    if (!out.proxy) {
      out.proxy = proxy.surface();
      out.proxy_origin = ProxyOrigin::kVisualHull;
      if (o.refine_proxy) {
        // The stored proxy only: the resampling keeps the hull and its own per-ray search
        // (through the refined mesh it measured 0.2-0.3 dB worse), so the samples do not change.
        ProxyRefineOptions ro = o.refine;
        ro.threads = o.depth.threads;
        ro.progress = o.depth.progress;
        TriangleMesh refined = refine_proxy(rig, proxy, *out.proxy, ro, &out.refine);
        // Most of an opaque textured surface is photo-consistent; a translucent volume's hull
        // is not (phantom 8 %, CT head 31 % of vertices moved; the textured mesh 94 %), and
        // trusting a refined hull there cost its depth-corrected views 0.2-0.6 dB: it keeps
        // the bare hull.
        const bool surface = double(out.refine.moved) >= kMinMovedShare * double(out.refine.vertices);
        char buf[200];
        std::snprintf(buf, sizeof buf, "photo-consistent: %llu of %llu hull vertices confident, %llu moved, mean %.3g%s",
                      (unsigned long long)out.refine.confident, (unsigned long long)out.refine.vertices,
                      (unsigned long long)out.refine.moved, out.refine.mean_shift,
                      surface ? "" : kProxyRefineRejected);
        out.metadata.emplace_back(kProxyRefineKey, buf);
        if (surface) {
          out.proxy = std::move(refined);
          out.proxy_origin = ProxyOrigin::kPhotoConsistentHull;
        }
        out.translucent = !surface;
      }
    }
    double miss = proxy_miss_share(rig, proxy);
    if (miss > 0.02) {
      char buf[200];
      std::snprintf(buf, sizeof buf,
                    "the proxy misses %.1f %% of the rays that see the object: they are blended at "
                    "their closest approach to it, or resampled quadrilinearly farther out (does the "
                    "proxy enclose the object?)",
                    100 * miss);
      out.warnings.push_back(buf);
    }
    DepthResampleOptions depth_options = o.depth;
    depth_options.search_chord = !o.proxy_mesh;  // the carved hull
    SLF_ASSIGN_OR_RETURN(auto src, DepthSource::Create(slabs, std::move(proxy), depth_options));
    const DepthSource& depth_source = *src;  // owns the proxy from here on
    out.source = std::shared_ptr<const RadianceSource>(std::move(src));
    const std::string depth_text = "depth (" + std::to_string(o.depth.cameras) + " cameras per ray" +
                                   (o.depth.occlusion ? ", occlusion" : "") + ")";
    if (o.resample == ResampleMode::kVolume || (o.resample == ResampleMode::kAuto && out.translucent)) {
      VolumeBackground bg;
      if (out.hull.fitted) {
        bg.alpha = out.hull.background_alpha;
        bg.colour = out.hull.background_colour;
      } else {
        bg.alpha = all_rgba(*slabs);
      }
      VolumeFitOptions vo = o.volume;
      vo.threads = o.depth.threads;
      vo.progress = o.depth.progress;
      SLF_ASSIGN_OR_RETURN(EmissionVolume volume, fit_emission_volume(rig, depth_source.proxy(), bg, vo, &out.volume));
      out.source = std::make_shared<VolumeSource>(std::move(volume), bg, out.source, out.centre);
      out.resample = "volume";
      char buf[240];
      std::snprintf(buf, sizeof buf,
                    "volume (emission-absorption fit: %d voxels a side, %llu active, %d epochs, RMS %.4f over "
                    "%llu source rays; rays that miss it: %s)",
                    out.volume.resolution, (unsigned long long)out.volume.active_voxels, out.volume.epochs,
                    out.volume.rms_last, (unsigned long long)out.volume.rays, depth_text.c_str());
      out.metadata.emplace_back("resample", buf);
    } else {
      out.resample = "depth";
      out.metadata.emplace_back("resample", depth_text);
    }
  } else {
    out.source = slabs;
    out.resample = "quadrilinear";
    out.proxy.reset();
    out.metadata.emplace_back("resample", "quadrilinear");
  }
  return out;
}

}  // namespace slf
