// Resampling a translucent object: an emission-absorption volume fitted to the source
// images (the way Plenoxels fits a voxel grid, without view dependence), then ray-cast for
// every field ray. What a translucent volume shows along a ray comes from every depth at
// once, so no single depth (DepthSource's photo-consistency) can say which pixels of the
// neighbouring cameras belong to it; a volume that reproduces every camera's image can.
#pragma once

#include <array>
#include <memory>
#include <vector>

#include <glm/vec3.hpp>

#include "converters/depth/camera_rig.h"
#include "converters/depth/visual_hull.h"
#include "format/core/progress.h"
#include "format/core/status.h"
#include "format/rays/radiance_source.h"

namespace slf {

struct VolumeFitOptions {
  // Voxels along the fitted grid's side, 8 to 128 (0: 1.25 voxels per source pixel across the
  // hull's box, 8 to 48).
  int resolution = 0;
  int epochs = 12;                          // passes of max_rays_per_epoch source rays
  int max_rays_per_epoch = 1250000;         // (each epoch takes the next ones of a shuffled list)
  int batch_rays = 8192;                    // rays per optimiser step, at most
  int min_steps = 1000;                     // optimiser steps, at least (smaller batches)
  // Adam's step sizes, falling tenfold over the fit. Measured at full size (CT head from 8 x 8
  // cameras, 12 views): density 0.05 / 0.025 / 0.0125: 33.60 / 33.87 / 33.95 dB. The gain's
  // slopes at a tenth of the colour's: faster, and sparse cameras fit noise into them (the fog
  // of volume_fit_test from 4 x 4 cameras, at density 0.05: gain 0.002 / 0.006 / 0.02: 30.8 /
  // 30.5 / 29.9 dB; the CT head: 33.60 / 33.59 / 33.52 dB).
  double colour_rate = 0.02;
  double density_rate = 0.0125;  // optical depth per voxel length
  double gain_rate = 0.002;
  int threads = 0;
  Progress::Mode progress = Progress::Mode::kAuto;
};

// What the background of the source images is: rays that leave the volume see it.
struct VolumeBackground {
  bool alpha = false;                  // RGBA sources: colour premultiplied, alpha fitted too
  std::array<float, 3> colour{0, 0, 0};  // RGB sources: the key colour behind the object
};

struct VolumeFitStats {
  int resolution = 0;
  uint64_t active_voxels = 0;
  uint64_t rays = 0;  // source rays that cross the volume
  int epochs = 0;
  double rms_first = 0, rms_last = 0;  // colour RMS error over the source rays, first and last epoch
};

// One sample along a ray: its cell (the base voxel and the fractions) and what it holds there.
struct VolumeTap {
  size_t base;
  float fx, fy, fz;
  float c[3];           // the colour towards the eye: base_colour * gain, at most 1
  float base_colour[3];
  float gain;
  float tau;
  float alpha;
  float through;  // light that reaches this sample from the eye's side
};

// A grid of voxels, each an emitted colour (premultiplied by nothing: the colour a sample
// adds where it is opaque) and an optical depth per voxel length; trilinear between
// voxel centres. Only voxels near the carved hull may be non-zero.
//
// The colour depends on the direction d the ray looks along, through a gain: c(d) = c0 *
// max(0, 1 + g . d), with g per voxel (trilinear, as the rest), clamped at 1 (in the fit as in
// rendering, so a fit never learns a colour the field cannot show). A translucent shell lit from
// one side shows its lit face from outside and its other face through the object (renderers
// of such volumes turn the shading normal towards the eye), and one colour per voxel cannot
// show both: measured at full size from 8 x 8 cameras, 12 views, the gain took the CT head from
// 33.12 to 33.60 dB (exact rays 34.32), and the emissive phantom, which has no such effect,
// was already within 0.2 dB of exact rays. A gain rather than Plenoxels' spherical harmonics
// (a slope per channel, nine floats): that measured the same (33.61 dB) at 1.6x the time, the
// fit and the conversion being bound by the volume's memory traffic.
class EmissionVolume {
 public:
  // Floats per voxel: r, g, b, tau, then the gain's slopes along x, y, z, and a 0 that keeps
  // a voxel at 32 bytes.
  static constexpr int kValues = 8;
  static constexpr int kTau = 3;
  static constexpr int kGain = 4;
  static constexpr int kPadding = 7;

  EmissionVolume() = default;
  EmissionVolume(const glm::dvec3& lo, double voxel, std::array<int, 3> size);

  const glm::dvec3& lo() const { return lo_; }
  double voxel() const { return voxel_; }
  const std::array<int, 3>& size() const { return n_; }
  // The kValues floats of voxel (x, y, z).
  float* at(int x, int y, int z) { return &values_[kValues * offset(x, y, z)]; }
  const float* at(int x, int y, int z) const { return &values_[kValues * offset(x, y, z)]; }
  std::vector<float>& values() { return values_; }
  const std::vector<float>& values() const { return values_; }
  std::vector<uint8_t>& active() { return active_; }
  const std::vector<uint8_t>& active() const { return active_; }
  // Per cell (indexed by its lowest corner): some corner active (after set_active_box()).
  const std::vector<uint8_t>& live() const { return live_; }
  // The box of the active voxels' reach (world), after set_active_box().
  void set_active_box();
  // The chord of a ray through the active voxels' box: false if it misses, or if its origin or
  // direction is not finite. From the origin on, or with `whole_line` the part behind the
  // origin too (t0 < 0: what a viewer further back along the ray sees in front of it).
  bool chord(const glm::dvec3& origin, const glm::dvec3& direction, double* t0, double* t1,
             bool whole_line = false) const;
  // Composites front to back: premultiplied colour and opacity of the volume along the
  // chord (sampled every half voxel, at fixed positions along the ray).
  void composite(const glm::dvec3& origin, const glm::dvec3& direction, double t0, double t1, float rgba[4]) const;
  // The squared error of composite() (plus the background, as `background` says) against
  // `target` (RGBA, premultiplied), and its gradient added into `grad` (kValues floats per
  // voxel; active voxels only). `scratch` is reused between calls.
  double add_gradient(const glm::dvec3& origin, const glm::dvec3& direction, double t0, double t1,
                      const float target[4], const VolumeBackground& background, float* grad,
                      std::vector<VolumeTap>* scratch) const;

  size_t offset(int x, int y, int z) const { return (size_t(z) * n_[1] + y) * n_[0] + x; }

 private:
  glm::dvec3 lo_{0.0};
  double voxel_ = 1;
  std::array<int, 3> n_{0, 0, 0};
  std::vector<float> values_;
  std::vector<uint8_t> active_;
  std::vector<uint8_t> live_;
  glm::dvec3 box_lo_{0.0}, box_hi_{0.0};
  bool has_box_ = false;
};

// Fits a volume to every camera of `rig` inside `hull` (its occupied voxels, dilated).
StatusOr<EmissionVolume> fit_emission_volume(const CameraRig& rig, const VoxelGrid& hull,
                                             const VolumeBackground& background, const VolumeFitOptions& options,
                                             VolumeFitStats* stats);

// Field rays through the fitted volume; rays that miss it go to `fallback`. A ray that looks
// into the field's sphere (its direction against the way from `sphere_centre` to its origin) is
// composited along its whole line through the volume: it stands for the line a viewer outside
// the sphere sees, and the fit may have put light outside the sphere in front of the vertex
// (the fitted voxels reach four voxels past the carved hull, and the sphere only one hull voxel).
class VolumeSource final : public RadianceSource {
 public:
  VolumeSource(EmissionVolume volume, VolumeBackground background, std::shared_ptr<const RadianceSource> fallback,
               const glm::dvec3& sphere_centre);
  void sample(std::span<const Ray> rays, std::span<RaySample> out) const override;
  // The fallback's parts, then "volume fit" (the rays the volume answered).
  std::vector<std::string> part_names() const override;
  bool bounds(glm::dvec3& lo, glm::dvec3& hi) const override { return fallback_->bounds(lo, hi); }
  const EmissionVolume& volume() const { return volume_; }

 private:
  EmissionVolume volume_;
  VolumeBackground background_;
  std::shared_ptr<const RadianceSource> fallback_;
  glm::dvec3 sphere_centre_;
  int part_ = 0;
};

}  // namespace slf
