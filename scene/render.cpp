// Ground-truth images, slab images, lumigraph cubes and their .lid description.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <sstream>

#include "converters/lightpack.h"
#include "format/core/file_io.h"
#include "format/core/parallel.h"
#include "scene/scene.h"

namespace slf {
namespace {

Image rgba_image(int width, int height) {
  Image im;
  im.width = width;
  im.height = height;
  im.channels = 4;
  im.source_float = true;
  im.source_bits = 32;
  im.data.assign(size_t(width) * size_t(height) * 4, 0.0f);
  return im;
}

// Uncovered rays are transparent black whatever a source put in them.
void store_row(const std::vector<RaySample>& samples, float* rgba) {
  for (size_t x = 0; x < samples.size(); ++x) {
    const RaySample& s = samples[x];
    rgba[4 * x + 0] = s.covered ? s.r : 0.0f;
    rgba[4 * x + 1] = s.covered ? s.g : 0.0f;
    rgba[4 * x + 2] = s.covered ? s.b : 0.0f;
    rgba[4 * x + 3] = s.covered ? s.a : 0.0f;
  }
}

void sample_row(const RadianceSource& source, const Camera& camera, int y, float* rgba) {
  std::vector<Ray> rays(size_t(camera.width));
  std::vector<RaySample> out(rays.size());
  for (int x = 0; x < camera.width; ++x) camera.ray(x + 0.5, y + 0.5, rays[x].origin, rays[x].direction);
  source.sample(rays, out);
  store_row(out, rgba);
}

glm::dvec3 bilerp(const glm::dvec3 q[4], double a, double b) {
  return (q[0] * (1.0 - a) + q[1] * a) * (1.0 - b) + (q[3] * (1.0 - a) + q[2] * a) * b;
}

std::string image_name(const SlabLayout& slab, int u, int v, const std::string& ext) {
  return slab.name + "." + std::to_string(u) + "." + std::to_string(v) + "." + ext;
}

Status check_slab(const SlabLayout& s) {
  if (s.name.empty() || s.name.find('/') != std::string::npos)
    return InvalidArgument("slab: name must be a plain file name, got \"" + s.name + "\"");
  if (s.nu < 1 || s.nv < 1 || s.ns < 1 || s.nt < 1 || s.nu > kMaxSlabCameras || s.nv > kMaxSlabCameras ||
      s.ns > kMaxSlabPixels || s.nt > kMaxSlabPixels)
    return InvalidArgument("slab '" + s.name + "': sample counts must be 1.." + std::to_string(kMaxSlabCameras) +
                           " cameras and 1.." + std::to_string(kMaxSlabPixels) + " pixels per side, got " +
                           std::to_string(s.nu) + " x " + std::to_string(s.nv) + " cameras of " +
                           std::to_string(s.ns) + " x " + std::to_string(s.nt) + " pixels");
  for (int k = 0; k < 4; ++k)
    for (int c = 0; c < 3; ++c)
      if (!std::isfinite(s.uv[k][c]) || !std::isfinite(s.st[k][c]))
        return InvalidArgument("slab '" + s.name + "': corners must be finite");
  return Status::Ok();
}

// One slab image: camera (u, v) looking through every st pixel centre.
Image render_slab_image(const RadianceSource& source, const SlabLayout& slab, int u, int v) {
  Image im = rgba_image(slab.ns, slab.nt);
  const glm::dvec3 eye =
      bilerp(slab.uv, slab.nu > 1 ? double(u) / (slab.nu - 1) : 0.5, slab.nv > 1 ? double(v) / (slab.nv - 1) : 0.5);
  std::vector<Ray> rays(size_t(slab.ns));
  std::vector<RaySample> out(rays.size());
  for (int j = 0; j < slab.nt; ++j) {
    const double t = 1.0 - (j + 0.5) / slab.nt;
    for (int i = 0; i < slab.ns; ++i) {
      const glm::dvec3 p = bilerp(slab.st, (i + 0.5) / slab.ns, t);
      const glm::dvec3 d = p - eye;
      const double len = glm::length(d);
      rays[i].origin = eye;
      rays[i].direction = len > 0.0 ? d / len : glm::dvec3(0.0, 0.0, 1.0);
    }
    source.sample(rays, out);
    store_row(out, &im.data[size_t(j) * im.width * 4]);
  }
  return im;
}

Status check_extension(const std::string& ext) {
  if (ext == "png" || ext == "exr" || ext == "tif" || ext == "tiff") return Status::Ok();
  return InvalidArgument("image extension must be png, exr, tif or tiff, got \"" + ext + "\"");
}

}  // namespace

StatusOr<Image> render_image(const RadianceSource& source, const Camera& camera, const RenderOptions& options) {
  if (const std::string why = camera.check(); !why.empty()) return InvalidArgument(why);
  Image im = rgba_image(camera.width, camera.height);
  Progress progress("rendering", uint64_t(camera.height), "rows", options.progress, options.progress_out);
  parallel_for(
      0, camera.height,
      [&](int64_t y) {
        sample_row(source, camera, int(y), &im.data[size_t(y) * im.width * 4]);
        progress.advance();
      },
      resolve_thread_count(options.threads));
  progress.finish();
  return im;
}

Status write_render(const Image& rgba, const std::string& path) {
  if (rgba.channels != 4) return Internal("write_render: expected an RGBA image");
  const ImageFileType type = image_type_from_path(path);
  if (type == ImageFileType::kExr) return write_image(path, rgba, ImageWriteOptions{32});
  // Integer formats: RGB, the premultiplied colour (= the colour over black or over the
  // scene's background, which rendering already composited).
  Image rgb;
  rgb.width = rgba.width;
  rgb.height = rgba.height;
  rgb.channels = 3;
  rgb.data.resize(size_t(rgb.width) * rgb.height * 3);
  for (size_t i = 0, n = size_t(rgb.width) * rgb.height; i < n; ++i)
    for (int c = 0; c < 3; ++c) rgb.data[3 * i + c] = rgba.data[4 * i + c];
  if (type == ImageFileType::kTiff) return write_image(path, rgb, ImageWriteOptions{16});
  if (type == ImageFileType::kPng) return write_image(path, rgb, ImageWriteOptions{8});
  return check_render_path(path);
}

Status check_render_path(const std::string& path) {
  const ImageFileType type = image_type_from_path(path);
  if (type == ImageFileType::kPng || type == ImageFileType::kExr || type == ImageFileType::kTiff) return Status::Ok();
  return InvalidArgument("'" + path + "': output must end in .png, .exr, .tif or .tiff");
}

Status render_image(const Scene& scene, const Camera& camera, const std::string& path, int threads) {
  SLF_RETURN_IF_ERROR(check_render_path(path));
  RenderOptions o;
  o.threads = threads;
  SLF_ASSIGN_OR_RETURN(Image im, render_image(scene, camera, o));
  return write_render(im, path);
}

std::vector<SlabLayout> cube_slabs(const CubeOptions& o) {
  // Per face: outward axis n, and the image's right (s) and up (t) axes as a camera outside
  // looking in sees them (right = -n x up). Side faces have up = +z; the top face has
  // up = -x, the bottom face up = +x (spec/scene.md, "Lumigraph cube").
  struct Face {
    const char* name;
    glm::dvec3 n, right, up;
  };
  const Face faces[6] = {
      {"px", {1, 0, 0}, {0, 1, 0}, {0, 0, 1}},   {"nx", {-1, 0, 0}, {0, -1, 0}, {0, 0, 1}},
      {"py", {0, 1, 0}, {-1, 0, 0}, {0, 0, 1}},  {"ny", {0, -1, 0}, {1, 0, 0}, {0, 0, 1}},
      {"pz", {0, 0, 1}, {0, 1, 0}, {-1, 0, 0}},  {"nz", {0, 0, -1}, {0, 1, 0}, {1, 0, 0}},
  };
  std::vector<SlabLayout> out;
  for (const Face& f : faces) {
    SlabLayout s;
    s.name = std::string("cube_") + f.name;
    const double sign[4][2] = {{-1, -1}, {1, -1}, {1, 1}, {-1, 1}};
    for (int k = 0; k < 4; ++k) {
      s.st[k] = f.n * o.st_distance + f.right * (sign[k][0] * o.st_half) + f.up * (sign[k][1] * o.st_half);
      s.uv[k] = f.n * o.uv_distance + f.right * (sign[k][0] * o.uv_half) + f.up * (sign[k][1] * o.uv_half);
    }
    s.nu = s.nv = o.samples_uv;
    s.ns = s.nt = o.samples_st;
    out.push_back(s);
  }
  return out;
}

Status render_slab_images(const RadianceSource& source, const SlabLayout& slab, const std::string& dir,
                          const std::string& extension, const RenderOptions& options) {
  SLF_RETURN_IF_ERROR(check_slab(slab));
  SLF_RETURN_IF_ERROR(check_extension(extension));
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) return IoError("'" + dir + "': cannot create the folder: " + ec.message());
  const int64_t n = int64_t(slab.nu) * slab.nv;
  Progress progress("rendering " + slab.name, uint64_t(n), "images", options.progress, options.progress_out);
  std::vector<Status> status(static_cast<size_t>(n));
  parallel_for(
      0, n,
      [&](int64_t k) {
        const int u = int(k % slab.nu), v = int(k / slab.nu);
        const Image im = render_slab_image(source, slab, u, v);
        status[size_t(k)] = write_render(im, (std::filesystem::path(dir) / image_name(slab, u, v, extension)).string());
        progress.advance();
      },
      resolve_thread_count(options.threads));
  progress.finish();
  for (const Status& s : status) SLF_RETURN_IF_ERROR(s);
  return Status::Ok();
}

Status write_slab_lid(const std::vector<SlabLayout>& slabs, const std::string& dir, const std::string& lid_name,
                      const std::string& extension) {
  if (slabs.empty() || slabs.size() > size_t(kLidMaxSlabId))
    return InvalidArgument("write_slab_lid: 1 to " + std::to_string(kLidMaxSlabId) + " slabs");
  std::vector<SlabDescription> desc;
  const double tex[4][2] = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  for (size_t i = 0; i < slabs.size(); ++i) {
    const SlabLayout& g = slabs[i];
    SLF_RETURN_IF_ERROR(check_slab(g));
    SlabDescription d;
    d.id = int(i);
    d.basename = g.name;
    for (int k = 0; k < 4; ++k) {
      d.uv[k] = {g.uv[k].x, g.uv[k].y, g.uv[k].z, 1.0, tex[k][0], tex[k][1]};
      d.st[k] = {g.st[k].x, g.st[k].y, g.st[k].z, 1.0, tex[k][0], tex[k][1]};
    }
    d.nu = g.nu;
    d.nv = g.nv;
    d.ns = g.ns;
    d.nt = g.nt;
    d.format = extension == "exr" ? SlabFormat::kRgba : SlabFormat::kRgb;
    desc.push_back(d);
  }
  // The converters' own writer, so what they parse is exactly what we wrote.
  const std::string text = format_lid(desc);
  return write_file_atomic((std::filesystem::path(dir) / lid_name).string(), text.data(), text.size());
}

Status render_cube(const RadianceSource& source, const CubeOptions& options, const std::string& dir) {
  if (!(options.st_half > 0.0) || !(options.st_distance >= 0.0) || !(options.uv_distance > options.st_distance) ||
      !(options.uv_half > 0.0) || !std::isfinite(options.uv_distance + options.uv_half + options.st_half))
    return InvalidArgument("cube: need 0 <= st_distance < uv_distance and st_half, uv_half > 0");
  SLF_RETURN_IF_ERROR(check_extension(options.extension));
  const auto slabs = cube_slabs(options);
  for (const SlabLayout& s : slabs) SLF_RETURN_IF_ERROR(render_slab_images(source, s, dir, options.extension, options.render));
  return write_slab_lid(slabs, dir, "cube.lid", options.extension);
}

}  // namespace slf
