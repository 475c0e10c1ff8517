// Light slabs in memory, and the Stanford lightpack description (.lid) that names them.
// A LightPack is a set of slabs; each slab is a 4-D array of colour samples indexed by
// (u, v) (which image) and (s, t) (which pixel), plus the two quadrilaterals that place the
// samples in space. Conventions (sample positions, row order, w = 0): spec/converters.md.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "format/core/status.h"
#include "format/image/image.h"

namespace slf {

constexpr int kLidMaxSlabId = 30;  // the original library's LF_MAXSLABS: ids are 0..29

// One corner of a slab plane: homogeneous position (w = 0: a point at infinity, i.e. the
// direction (x, y, z)) and the texture coordinates that the corner's (u, v) or (s, t) take.
struct SlabCorner {
  double x = 0, y = 0, z = 0, w = 1;
  double s = 0, t = 0;
};
using SlabQuad = std::array<SlabCorner, 4>;

enum class SlabFormat : uint8_t { kRgb = 3, kRgba = 4 };

struct SlabDescription {
  int id = 0;
  std::string basename;  // as written in the .lid: images are <basename>.<u>.<v>.<ext>
  SlabQuad uv{};
  SlabQuad st{};
  int nu = 0, nv = 0;    // SAMPLES_UV: images in u and v
  int ns = 0, nt = 0;    // SAMPLES_ST: pixels per image in s (columns) and t (rows)
  SlabFormat format = SlabFormat::kRgb;
  int channels() const { return int(format); }
};

// Where the samples of a slab sit on its quads. The defaults are the published authoring
// scripts' convention; the others are options because sources disagree.
enum class UvSampling : uint8_t {
  kEdges,        // camera i at i / (nu - 1): the first and last cameras on the quad's edges
  kCellCentres,  // camera i at (i + 0.5) / nu
};
enum class StSampling : uint8_t {
  kPixelCentres,  // pixel j centred at (j + 0.5) / ns: the image spans the quad edge to edge
  kEdges,         // pixel j at j / (ns - 1)
};
enum class RowOrder : uint8_t {
  kTopFirst,     // file row 0 holds t index nt - 1 (t grows upwards in the picture)
  kBottomFirst,  // file row 0 holds t index 0
};
// A uv quad at infinity (w = 0) holds directions. By default a corner (x, y, z, 0) is where
// the orthographic camera sits, infinitely far along +(x, y, z), so its rays travel along
// -(x, y, z) towards the st quad; kViewDirection reads the corners as the rays' direction.
enum class InfiniteUv : uint8_t { kCameraDirection, kViewDirection };
struct SlabConventions {
  UvSampling uv = UvSampling::kEdges;
  StSampling st = StSampling::kPixelCentres;
  RowOrder rows = RowOrder::kTopFirst;
  InfiniteUv infinite_uv = InfiniteUv::kCameraDirection;
};

// Samples are kept in the narrowest type that holds the source exactly.
enum class SampleStorage : uint8_t { kU8, kU16, kF32 };

// One slab with its samples. Index order: u, v, t, s, channel (channel fastest); t index 0
// is the bottom of the st quad whatever the file's row order.
class LightSlab {
 public:
  // Checks the description (sizes, limits) and allocates zeroed samples.
  static StatusOr<LightSlab> Create(SlabDescription description, SampleStorage storage,
                                    uint64_t max_samples = uint64_t(1) << 32);

  const SlabDescription& description() const { return desc_; }
  SampleStorage storage() const { return storage_; }
  uint64_t sample_bytes() const;

  // Channel c (0..channels-1) of sample (u, v, s, t), in [0, 1] (float storage: as stored).
  float sample(int u, int v, int s, int t, int c) const {
    size_t i = index(u, v, s, t) + size_t(c);
    switch (storage_) {
      case SampleStorage::kU8: return u8_[i] * (1.0f / 255.0f);
      case SampleStorage::kU16: return u16_[i] * (1.0f / 65535.0f);
      default: return f32_[i];
    }
  }
  // The samples in index order (the array of `storage()`; the others are empty), for loops
  // that hoist sample()'s index arithmetic out of their inner loop.
  const uint8_t* u8_data() const { return u8_.data(); }
  const uint16_t* u16_data() const { return u16_.data(); }
  const float* f32_data() const { return f32_.data(); }
  // Stores values (clamped to [0, 1] for integer storage; NaN stored as 0).
  void set_sample(int u, int v, int s, int t, const float* channels);

  // Image (u, v) in file orientation (row order as given), `channels()` channels.
  Image image(int u, int v, RowOrder rows) const;
  // Replaces image (u, v); the picture must be ns x nt. Grey/grey+alpha/RGB/RGBA are
  // accepted (grey is replicated, a missing alpha is 1, an extra alpha is dropped for RGB).
  Status set_image(int u, int v, const Image& picture, RowOrder rows);

 private:
  size_t index(int u, int v, int s, int t) const {
    return ((((size_t(u) * desc_.nv + v) * desc_.nt + t) * desc_.ns + s) * desc_.channels());
  }
  SlabDescription desc_;
  SampleStorage storage_ = SampleStorage::kU8;
  std::vector<uint8_t> u8_;
  std::vector<uint16_t> u16_;
  std::vector<float> f32_;
};

struct LightPack {
  std::vector<LightSlab> slabs;
  SlabConventions conventions;
  std::string origin;  // file or folder it came from (for messages)
  // Cameras (u, v) left out of every slab (hold_out_cameras): the depth-aware resampler and
  // the silhouette fit never look at them, so a conversion can be scored against them.
  std::vector<std::array<int, 2>> held_out;
  bool is_held_out(int u, int v) const;
};

// Leaves camera (u, v) of every slab out of the conversion: records it in `held_out` and
// replaces its image by the mean of its grid neighbours (u +- 1, v +- 1 that exist and are
// not held out), which is what interpolating across the gap in (u, v) gives at the camera.
// An index outside some slab's nu x nv is an error naming the slab.
Status hold_out_cameras(LightPack& pack, const std::vector<std::array<int, 2>>& cameras);

// ---- .lid text --------------------------------------------------------------------------

struct LidLimits {
  int max_slabs = kLidMaxSlabId;      // ids must be below this
  int max_samples_uv = 4096;          // per axis
  int max_samples_st = 1 << 15;       // per axis
  uint64_t max_file_bytes = 16 << 20;
};

// Parses a .lid. Errors name the file, line and field, e.g.
// "'x.lid' line 12: SAMPLES_UV: expected 2 positive integers, got \"4 -1\"".
// Plane geometry (coplanarity, degeneracy) is checked too, so a parsed slab can be sampled.
StatusOr<std::vector<SlabDescription>> parse_lid(const std::string& path, const LidLimits& limits = {});
StatusOr<std::vector<SlabDescription>> parse_lid_text(std::string_view text, const std::string& file_name,
                                                       const LidLimits& limits = {});
// The .lid text for `slabs` (deterministic; numbers printed exactly with %.17g).
std::string format_lid(const std::vector<SlabDescription>& slabs);

// ---- loading and writing whole packs ------------------------------------------------------

struct LidLoadOptions {
  SlabConventions conventions;
  // Basenames are resolved against this folder; empty = the .lid's own folder.
  std::string image_root;
  // Extensions tried in order for <basename>.<u>.<v>.<ext> (the first that exists wins).
  std::vector<std::string> extensions = {"rgb", "sgi", "rgba", "bw", "tif", "tiff", "png", "exr"};
  LidLimits limits;
  ImageLimits image_limits;
  int threads = 0;  // images are read in parallel
};

// The image path of (u, v) with the given extension: <root>/<basename>.<u>.<v>.<ext>.
std::string slab_image_path(const std::string& root, const SlabDescription& slab, int u, int v,
                            const std::string& extension);

// Reads the .lid and every image. Storage per slab: 8-bit sources -> kU8, 16-bit -> kU16,
// float/half -> kF32 (the widest over the slab's images). Missing images or images of the
// wrong size are errors naming the image file and the slab.
StatusOr<LightPack> load_lid(const std::string& path, const LidLoadOptions& options = {});
// The same for descriptions from elsewhere (a JSON cube, a .lif-less pack): images are
// looked up under `root`; `origin` names the pack in messages.
StatusOr<LightPack> load_lid_slabs(const std::vector<SlabDescription>& slabs, const std::string& root,
                                   const std::string& origin, const LidLoadOptions& options = {});

struct LidWriteOptions {
  std::string extension = "png";  // png, tif, exr, rgb
  int bits = 8;                   // as ImageWriteOptions::bits
  SlabConventions conventions;    // only `rows` matters for writing
  int threads = 0;
};

// Writes `<path>` and every image beside it: image (u, v) of a slab goes to
// <folder of path>/<basename>.<u>.<v>.<ext> (sub-folders of basename are created).
// Basenames must be relative and must not contain "..". Each file is written atomically.
Status write_lid(const std::string& path, const LightPack& pack, const LidWriteOptions& options = {});

}  // namespace slf
