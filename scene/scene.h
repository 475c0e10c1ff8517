// Ray-cast scenes: the ground truth every light field is compared with, and a
// RadianceSource the converters sample directly. A scene is a volume (the analytic
// Shepp-Logan head phantom, analytic ellipsoids, or a raw voxel grid) or a set of
// triangle meshes, with exactly the effects its description names (spec/scene.md).
#pragma once

#include <cstdint>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "format/core/progress.h"
#include "format/core/status.h"
#include "format/geometry/positional_sphere.h"
#include "format/image/image.h"
#include "format/mesh/mesh.h"
#include "format/rays/camera.h"
#include "format/rays/radiance_source.h"
#include "scene/effects.h"
#include "scene/phantom.h"

namespace slf {

namespace scene_detail {
struct SceneData;
}

// How Scene::surface finds a volume's surface (spec/scene.md, "The scene's surface").
struct SurfaceOptions {
  int resolution = 128;   // voxels along the bounding box's longest side
  int view_level = 1;     // icosahedron level of the depth-map directions (1: 42 views)
  double opacity = 0.5;   // the accumulated opacity that counts as the first hit
  int threads = 0;
};

struct SceneLimits {
  uint64_t max_json_bytes = uint64_t(16) << 20;
  uint64_t max_voxels = uint64_t(1) << 28;       // raw volumes (4 bytes each in memory)
  uint64_t max_raw_bytes = uint64_t(1) << 30;
  MeshLimits mesh;
  ImageLimits texture;
};

// A scene is immutable once built, so sample() is thread-safe.
//
// sample() semantics: rgb is the light composited front to back along the viewing ray,
// premultiplied (i.e. over black) with a = accumulated opacity; covered = true where the
// ray meets the scene's bounding box. A scene with the background effect covers every ray:
// rgb is composited over the background colour and a = 1. source = 0 where covered.
class Scene : public RadianceSource {
 public:
  explicit Scene(std::shared_ptr<const scene_detail::SceneData> data);
  ~Scene() override;

  void sample(std::span<const Ray> rays, std::span<RaySample> out) const override;
  std::vector<std::string> part_names() const override;
  bool bounds(glm::dvec3& lo, glm::dvec3& hi) const override;

  // Runs a chosen pipeline instead of the scene's own (tests, benchmarks): a plan may add
  // effects the scene does not name; their parameters then come from the scene (e.g. a
  // specular weight of 0 makes Phong equal Lambert).
  void sample_with_plan(const RenderPlan& plan, std::span<const Ray> rays,
                        std::span<RaySample> out) const;

  // The surface the scene's rays see, in the scene's (world) frame, counter-clockwise seen
  // from outside. Mesh scenes: their triangles, exactly. Volumes: where the accumulated
  // opacity along a ray first reaches options.opacity (with the scene's own transparency
  // setting), found by carving a voxel grid with depth maps from many directions and taking
  // the carved solid's voxel faces (at most half a voxel's diagonal off the true depth where
  // a view sees the point). kInvalidArgument for bad options; an empty scene gives an empty
  // mesh (no triangles).
  StatusOr<TriangleMesh> surface(const SurfaceOptions& options = {}) const;
  // Where the ray first reaches `opacity` (the distance along the unit direction), or a
  // negative value if it never does.
  double first_hit_depth(const Ray& ray, double opacity) const;

  const EffectSet& effects() const;
  RenderPlan plan() const { return RenderPlan::from(effects()); }
  const std::string& name() const;
  // Whether the scene is a triangle mesh: opaque, its surface() exactly what its rays see.
  bool is_surface() const;
  // One line: kind, size, effects ("volume (analytic, 11 ellipsoids); lambert, ...").
  std::string describe() const;

 private:
  std::shared_ptr<const scene_detail::SceneData> data_;
};

// Reads a scene description (JSON, spec/scene.md); paths inside it are relative to its folder.
StatusOr<std::unique_ptr<Scene>> load_scene(const std::string& path, const SceneLimits& limits = {});
// The same from text; `base_dir` resolves relative paths, `name` labels errors.
StatusOr<std::unique_ptr<Scene>> parse_scene(const std::string& json_text, const std::string& base_dir,
                                             const std::string& name, const SceneLimits& limits = {});

// The embedded default: the analytic Kak-Slaney phantom with skin, inside [-1, 1]^3,
// default transfer function (opaque skull, semi-transparent skin), Lambert shading with
// one light, transparency on, black background off (spec/scene.md, "Default scene").
std::unique_ptr<Scene> make_phantom_scene(const PhantomOptions& options = {});
// The JSON text of that default scene (what scene/examples/phantom.json holds).
std::string phantom_scene_json();

// Built-in scenes for fidelity benchmarks, generated in code (spec/scene.md 1.4).
// An opaque textured mesh: a torus tilted 45 degrees with a square post through its hole,
// a checker-and-stripe texture, Lambert with one light; alpha is 0 or 1 on every ray.
std::unique_ptr<Scene> make_textured_mesh_scene();
// A CT-style 16-bit raw voxel volume (72 x 88 x 88, trilinear): a synthetic head whose
// opaque contrast-filled structures show through a semi-transparent bone shell.
std::unique_ptr<Scene> make_ct_volume_scene();
// The names `slf render-scene --builtin` takes: "phantom", "textured-mesh", "ct-volume".
std::vector<std::string> builtin_scene_names();
StatusOr<std::unique_ptr<Scene>> make_builtin_scene(const std::string& name);

// A source's samples with straight alpha, what a 4-channel field stores: Scene::sample is
// premultiplied, so colour is divided by alpha (alpha-0 rays keep no colour).
class StraightAlphaSource final : public RadianceSource {
 public:
  explicit StraightAlphaSource(const RadianceSource& premultiplied) : source_(premultiplied) {}
  void sample(std::span<const Ray> rays, std::span<RaySample> out) const override;
  std::vector<std::string> part_names() const override { return source_.part_names(); }
  bool bounds(glm::dvec3& lo, glm::dvec3& hi) const override { return source_.bounds(lo, hi); }

 private:
  const RadianceSource& source_;
};

// ---------------------------------------------------------------- outputs
struct RenderOptions {
  int threads = 0;  // 0: resolve_thread_count()
  Progress::Mode progress = Progress::Mode::kAuto;
  std::FILE* progress_out = stderr;
};

// One image: RGBA float, premultiplied (see Scene::sample), row 0 at the top.
StatusOr<Image> render_image(const RadianceSource& source, const Camera& camera,
                             const RenderOptions& options = {});
// Writes by extension: .png = 8-bit RGB (colour over black, or over the background);
// .exr = 32-bit float RGBA, premultiplied; .tif/.tiff = 16-bit RGB.
Status write_render(const Image& rgba, const std::string& path);
// Ok when write_render can write `path` (by its extension): check before a long render.
Status check_render_path(const std::string& path);
Status render_image(const Scene& scene, const Camera& camera, const std::string& path, int threads);

// A two-plane slab with finite planes: corners in order (0,0) (1,0) (1,1) (0,1) of (u,v)
// resp. (s,t). Camera (u, v) sits at uv(u / (nu - 1), v / (nv - 1)); image pixel (i, j),
// row 0 at the top, looks through st((i + 0.5) / ns, 1 - (j + 0.5) / nt).
constexpr int kMaxSlabCameras = 4096;  // nu, nv
constexpr int kMaxSlabPixels = 32768;  // ns, nt
struct SlabLayout {
  std::string name;  // basename of the images
  glm::dvec3 uv[4];
  glm::dvec3 st[4];
  int nu = 8, nv = 8, ns = 64, nt = 64;
};

// Face n of the cube has its uv (camera) plane at n * uv_distance and its st plane at
// n * st_distance, each a square about the axis. The defaults put every st plane through
// the centre (least parallax blur for an object about the origin) and let the six slabs
// see every line through a sphere of radius 1.15 (spec/scene.md, "Lumigraph cube").
struct CubeOptions {
  double st_distance = 0.0;  // 0: through the centre; st_half: on the faces of a cube
  double st_half = 1.8;
  double uv_distance = 3.0;
  double uv_half = 4.5;
  int samples_uv = 8;       // cameras per side
  int samples_st = 64;      // pixels per side
  std::string extension = "png";  // png (8-bit), exr (float RGBA), tif (16-bit)
  RenderOptions render;
};

// The six slabs of a lumigraph cube, faces +x -x +y -y +z -z.
std::vector<SlabLayout> cube_slabs(const CubeOptions& options);
// Renders one slab's nu * nv images into `dir` as <name>.<u>.<v>.<ext>.
Status render_slab_images(const RadianceSource& source, const SlabLayout& slab, const std::string& dir,
                          const std::string& extension, const RenderOptions& options);
// Writes `dir`/<lid_name> describing the slabs (Stanford .lid text, via the converters'
// format_lid): slab i gets id i; FORMAT RGBA for .exr images, else RGB.
Status write_slab_lid(const std::vector<SlabLayout>& slabs, const std::string& dir, const std::string& lid_name,
                      const std::string& extension);
// Renders the six slabs' images (6 * samples_uv^2 of samples_st^2 pixels) into `dir` and
// writes `dir`/cube.lid.
Status render_cube(const RadianceSource& source, const CubeOptions& options, const std::string& dir);

}  // namespace slf
