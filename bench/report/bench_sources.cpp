// What `slf bench` measures with (bench_sources.h): the sampled field, its replay to the
// converter, and the baselines' colour sources.
#include "bench/report/bench_sources.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <csetjmp>
#include <cstdio>
#include <cstring>
#include <mutex>

#include <jpeglib.h>
#include <zstd.h>

#include "format/core/parallel.h"
#include "format/image/image.h"

namespace slf::bench {
namespace {

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

bool origin_less(const glm::dvec3& a, const glm::dvec3& b) {
  if (a.x != b.x) return a.x < b.x;
  if (a.y != b.y) return a.y < b.y;
  return a.z < b.z;
}

// RGB of one sphere (3 bytes per cell, row-major) filtered by `stencil`; alpha 255.
void filter_sphere(const uint8_t* rgb, int width, const CellStencil& stencil, uint8_t* out) {
  float sum[3] = {0, 0, 0};
  for (int k = 0; k < stencil.count; ++k) {
    const uint8_t* px = rgb + (size_t(stencil.cells[k].row) * size_t(width) + size_t(stencil.cells[k].col)) * 3;
    for (int c = 0; c < 3; ++c) sum[c] += stencil.weights[k] * float(px[c]);
  }
  for (int c = 0; c < 3; ++c) out[c] = uint8_t(std::clamp(std::lround(sum[c]), 0L, 255L));
  out[3] = 255;
}

// A colour source over units of spheres: a frame's vertices are grouped by unit, each unit is
// made available once (decoded, or pointed at) and its spheres looked up.
class UnitColourSource : public VertexColourSource {
 public:
  UnitColourSource(int64_t vertices, DirectionalSphere sphere, int spheres_per_unit, int threads)
      : vertices_(vertices), sphere_(sphere), spheres_per_unit_(spheres_per_unit), threads_(threads) {}

  int64_t vertex_count() const override { return vertices_; }
  bool has_alpha() const override { return false; }

  Status colours_for_direction(const glm::dvec3& direction, std::span<const uint32_t> vertices,
                               ColourFilter filter, std::span<uint8_t> rgba_out) override {
    const CellStencil stencil = stencil_for(sphere_, direction, filter);
    return run(vertices, rgba_out, [&](size_t) { return stencil; });
  }
  Status colours_for_directions(std::span<const glm::dvec3> directions, std::span<const uint32_t> vertices,
                                ColourFilter filter, std::span<uint8_t> rgba_out) override {
    if (directions.size() != vertices.size()) return InvalidArgument("one direction per vertex expected");
    return run(vertices, rgba_out, [&](size_t i) { return stencil_for(sphere_, directions[i], filter); });
  }

 protected:
  // Fills `scratch` (if needed) and returns the unit's spheres: RGB, sphere after sphere.
  virtual StatusOr<const uint8_t*> unit_rgb(int64_t unit, std::vector<uint8_t>& scratch) const = 0;

 private:
  template <typename StencilOf>
  Status run(std::span<const uint32_t> vertices, std::span<uint8_t> rgba_out, const StencilOf& stencil_of) {
    if (rgba_out.size() != vertices.size() * 4) return InvalidArgument("output size mismatch");
    // Runs of consecutive list entries in one unit (the renderer lists vertices ascending).
    runs_.clear();
    for (size_t i = 0; i < vertices.size(); ++i) {
      if (vertices[i] >= uint64_t(vertices_)) return InvalidArgument("vertex out of range");
      const int64_t unit = int64_t(vertices[i]) / spheres_per_unit_;
      if (runs_.empty() || runs_.back().unit != unit) runs_.push_back({unit, i, i});
      runs_.back().end = i + 1;
    }
    const size_t sphere_bytes = size_t(sphere_.cell_count()) * 3;
    std::mutex failure_mutex;
    Status failure;
    parallel_for(0, int64_t(runs_.size()), [&](int64_t r) {
      thread_local std::vector<uint8_t> scratch;
      const Run& run = runs_[size_t(r)];
      auto rgb = unit_rgb(run.unit, scratch);
      if (!rgb.ok()) {
        std::lock_guard lock(failure_mutex);
        if (failure.ok()) failure = rgb.status();
        return;
      }
      for (size_t i = run.begin; i < run.end; ++i) {
        const size_t in_unit = size_t(vertices[i] - uint64_t(run.unit) * uint64_t(spheres_per_unit_));
        filter_sphere(*rgb + in_unit * sphere_bytes, sphere_.width(), stencil_of(i), &rgba_out[i * 4]);
      }
    }, threads_);
    return failure;
  }

  struct Run {
    int64_t unit;
    size_t begin, end;
  };
  int64_t vertices_;
  DirectionalSphere sphere_;
  int spheres_per_unit_;
  int threads_;
  std::vector<Run> runs_;
};

// The raw field: one "unit" per sphere, served straight from memory.
class RawColourSource final : public UnitColourSource {
 public:
  RawColourSource(const SampledField& field, int threads)
      : UnitColourSource(field.vertex_count(), field.sphere, 1, threads) {
    rgb_.resize(size_t(field.raw_bytes()));
    const size_t n = size_t(field.vertex_count()) * size_t(field.sphere_size());
    for (size_t i = 0; i < n; ++i) std::memcpy(&rgb_[i * 3], &field.samples[i * 4], 3);
    sphere_bytes_ = size_t(field.sphere_size()) * 3;
  }

 protected:
  StatusOr<const uint8_t*> unit_rgb(int64_t unit, std::vector<uint8_t>&) const override {
    return rgb_.data() + size_t(unit) * sphere_bytes_;
  }

 private:
  std::vector<uint8_t> rgb_;
  size_t sphere_bytes_ = 0;
};

// Raw bytes of a unit's spheres, sphere after sphere (zero past the last vertex).
std::vector<uint8_t> unit_raw(const SampledField& field, int64_t unit, int spheres_per_unit) {
  const size_t sphere_bytes = size_t(field.sphere_size()) * 3;
  std::vector<uint8_t> raw(sphere_bytes * size_t(spheres_per_unit), 0);
  for (int s = 0; s < spheres_per_unit; ++s) {
    const int64_t v = unit * spheres_per_unit + s;
    if (v >= field.vertex_count()) break;
    const uint8_t* in = field.sphere_samples(v);
    for (size_t i = 0; i < size_t(field.sphere_size()); ++i) std::memcpy(&raw[s * sphere_bytes + i * 3], &in[i * 4], 3);
  }
  return raw;
}

int64_t unit_count(const SampledField& field, int spheres_per_unit) {
  return (field.vertex_count() + spheres_per_unit - 1) / spheres_per_unit;
}

class ZstdColourSource final : public UnitColourSource {
 public:
  ZstdColourSource(const SampledField& field, std::vector<std::vector<uint8_t>> units, int spheres_per_unit, int threads)
      : UnitColourSource(field.vertex_count(), field.sphere, spheres_per_unit, threads),
        units_(std::move(units)),
        unit_bytes_(size_t(field.sphere_size()) * 3 * size_t(spheres_per_unit)) {}

 protected:
  StatusOr<const uint8_t*> unit_rgb(int64_t unit, std::vector<uint8_t>& scratch) const override {
    scratch.resize(unit_bytes_);
    const auto& coded = units_[size_t(unit)];
    const size_t n = ZSTD_decompress(scratch.data(), scratch.size(), coded.data(), coded.size());
    if (ZSTD_isError(n) || n != unit_bytes_)
      return Status(ErrorCode::kInternal, "zstd baseline: unit " + std::to_string(unit) + " did not decode");
    return scratch.data();
  }

 private:
  std::vector<std::vector<uint8_t>> units_;
  size_t unit_bytes_;
};

// ---------------------------------------------------------------- libjpeg
// libjpeg reports errors through error_exit, which must not return: jump back out.
struct JpegError {
  jpeg_error_mgr mgr;
  std::jmp_buf jump;
};
[[noreturn]] void jpeg_error_exit(j_common_ptr info) {
  std::longjmp(reinterpret_cast<JpegError*>(info->err)->jump, 1);
}

// Only plain data lives between setjmp and longjmp here (no destructors are skipped).
bool jpeg_encode(const uint8_t* rgb, int width, int height, int quality,
                 std::vector<uint8_t>& out) {
  jpeg_compress_struct c;
  JpegError err;
  c.err = jpeg_std_error(&err.mgr);
  err.mgr.error_exit = jpeg_error_exit;
  unsigned char* buffer = nullptr;
  unsigned long size = 0;
  if (setjmp(err.jump)) {
    jpeg_destroy_compress(&c);
    std::free(buffer);
    return false;
  }
  jpeg_CreateCompress(&c, JPEG_LIB_VERSION, sizeof(c));
  jpeg_mem_dest(&c, &buffer, &size);
  c.image_width = JDIMENSION(width);
  c.image_height = JDIMENSION(height);
  c.input_components = 3;
  c.in_color_space = JCS_RGB;
  jpeg_set_defaults(&c);
  jpeg_set_quality(&c, quality, TRUE);
  jpeg_start_compress(&c, TRUE);
  while (c.next_scanline < c.image_height) {
    JSAMPROW row = const_cast<JSAMPROW>(rgb + size_t(c.next_scanline) * size_t(width) * 3);
    jpeg_write_scanlines(&c, &row, 1);
  }
  jpeg_finish_compress(&c);
  jpeg_destroy_compress(&c);
  out.assign(buffer, buffer + size);
  std::free(buffer);
  return true;
}

bool jpeg_decode(const std::vector<uint8_t>& coded, int width, int height, uint8_t* rgb) {
  jpeg_decompress_struct d;
  JpegError err;
  d.err = jpeg_std_error(&err.mgr);
  err.mgr.error_exit = jpeg_error_exit;
  if (setjmp(err.jump)) {
    jpeg_destroy_decompress(&d);
    return false;
  }
  jpeg_CreateDecompress(&d, JPEG_LIB_VERSION, sizeof(d));
  jpeg_mem_src(&d, coded.data(), (unsigned long)coded.size());
  jpeg_read_header(&d, TRUE);
  d.out_color_space = JCS_RGB;
  jpeg_start_decompress(&d);
  if (int(d.output_width) != width || int(d.output_height) != height || d.output_components != 3) {
    jpeg_destroy_decompress(&d);
    return false;
  }
  while (d.output_scanline < d.output_height) {
    JSAMPROW row = rgb + size_t(d.output_scanline) * size_t(width) * 3;
    jpeg_read_scanlines(&d, &row, 1);
  }
  jpeg_finish_decompress(&d);
  jpeg_destroy_decompress(&d);
  return true;
}

// Unit raw bytes (sphere after sphere) <-> the unit image (spheres tiled, `columns` across).
void tile(const uint8_t* spheres, const UnitTiling& t, int sw, int sh, uint8_t* image) {
  for (int s = 0; s < t.spheres_per_unit; ++s) {
    const int x0 = (s % t.columns) * sw, y0 = (s / t.columns) * sh;
    for (int y = 0; y < sh; ++y)
      std::memcpy(image + (size_t(y0 + y) * t.width + x0) * 3, spheres + (size_t(s) * sh + y) * sw * 3, size_t(sw) * 3);
  }
}
void untile(const uint8_t* image, const UnitTiling& t, int sw, int sh, uint8_t* spheres) {
  for (int s = 0; s < t.spheres_per_unit; ++s) {
    const int x0 = (s % t.columns) * sw, y0 = (s / t.columns) * sh;
    for (int y = 0; y < sh; ++y)
      std::memcpy(spheres + (size_t(s) * sh + y) * sw * 3, image + (size_t(y0 + y) * t.width + x0) * 3, size_t(sw) * 3);
  }
}

class JpegColourSource final : public UnitColourSource {
 public:
  JpegColourSource(const SampledField& field, std::vector<std::vector<uint8_t>> units, UnitTiling tiling, int threads)
      : UnitColourSource(field.vertex_count(), field.sphere, tiling.spheres_per_unit, threads),
        units_(std::move(units)), tiling_(tiling), sw_(field.sphere.width()), sh_(field.sphere.height()) {}

 protected:
  StatusOr<const uint8_t*> unit_rgb(int64_t unit, std::vector<uint8_t>& scratch) const override {
    const size_t image_bytes = size_t(tiling_.width) * size_t(tiling_.height) * 3;
    scratch.resize(2 * image_bytes);
    if (!jpeg_decode(units_[size_t(unit)], tiling_.width, tiling_.height, scratch.data()))
      return Status(ErrorCode::kInternal, "jpeg baseline: unit " + std::to_string(unit) + " did not decode");
    untile(scratch.data(), tiling_, sw_, sh_, scratch.data() + image_bytes);
    return scratch.data() + image_bytes;
  }

 private:
  std::vector<std::vector<uint8_t>> units_;
  UnitTiling tiling_;
  int sw_, sh_;
};

StatusOr<std::vector<std::vector<uint8_t>>> jpeg_units(const SampledField& field, int quality, int threads) {
  const UnitTiling t = unit_tiling(field.sphere);
  const int64_t n = unit_count(field, t.spheres_per_unit);
  std::vector<std::vector<uint8_t>> units(static_cast<size_t>(n));
  std::vector<uint8_t> failed(static_cast<size_t>(n), 0);
  parallel_for(0, n, [&](int64_t u) {
    const std::vector<uint8_t> raw = unit_raw(field, u, t.spheres_per_unit);
    std::vector<uint8_t> image(size_t(t.width) * size_t(t.height) * 3, 0);
    tile(raw.data(), t, field.sphere.width(), field.sphere.height(), image.data());
    if (!jpeg_encode(image.data(), t.width, t.height, quality, units[size_t(u)])) failed[size_t(u)] = 1;
  }, threads);
  if (std::find(failed.begin(), failed.end(), 1) != failed.end())
    return Status(ErrorCode::kInternal, "jpeg baseline: libjpeg failed to encode a unit");
  return units;
}

uint64_t coded_bytes(const std::vector<std::vector<uint8_t>>& units) {
  uint64_t total = 8 * uint64_t(units.size());
  for (const auto& u : units) total += u.size();
  return total;
}

}  // namespace

StatusOr<SampledField> sample_field(const RadianceSource& source, PositionalBase base, int positional_level,
                                    int directional_level, int threads, Progress::Mode progress) {
  const auto t0 = std::chrono::steady_clock::now();
  SampledField f;
  f.base = base;
  f.positional_level = positional_level;
  SLF_ASSIGN_OR_RETURN(f.mesh, make_positional_sphere(base, positional_level));
  SLF_ASSIGN_OR_RETURN(f.sphere, DirectionalSphere::Create(directional_level, DirectionalMap::kOctahedral));
  BuildOptions options;
  options.positional_base = base;
  options.positional_level = positional_level;
  options.directional_level = directional_level;
  SLF_RETURN_IF_ERROR(derive_sphere(source, options, &f.centre, &f.radius));
  const int W = f.sphere.width(), H = f.sphere.height();
  f.directions.resize(size_t(W) * size_t(H));
  for (int r = 0; r < H; ++r)
    for (int c = 0; c < W; ++c) f.directions[size_t(r) * W + c] = f.sphere.centre(Cell{r, c});
  const size_t D = f.directions.size();
  f.samples.resize(f.mesh.vertices.size() * D * 4);
  Progress bar("ray casting", f.mesh.vertices.size(), "spheres", progress);
  parallel_for(0, f.vertex_count(), [&](int64_t v) {
    std::vector<Ray> rays(D);
    std::vector<RaySample> out(D);
    const glm::dvec3 p = f.centre + f.radius * f.mesh.vertices[size_t(v)];
    for (size_t i = 0; i < D; ++i) rays[i] = Ray{p, f.directions[i]};
    source.sample(rays, out);
    uint8_t* px = f.samples.data() + size_t(v) * D * 4;
    for (size_t i = 0; i < D; ++i, px += 4) {
      // What the converter stores: the codes of covered rays, else the background (0 here).
      if (out[i].covered) {
        px[0] = to_u8(out[i].r);
        px[1] = to_u8(out[i].g);
        px[2] = to_u8(out[i].b);
        px[3] = 1;
      } else {
        px[0] = px[1] = px[2] = px[3] = 0;
      }
    }
    bar.advance();
  }, threads);
  bar.finish();
  f.seconds = seconds_since(t0);
  return f;
}

ReplaySource::ReplaySource(const SampledField& field, const RadianceSource& fallback)
    : field_(field), fallback_(fallback) {
  sorted_origins_.reserve(field.mesh.vertices.size());
  for (size_t v = 0; v < field.mesh.vertices.size(); ++v)
    sorted_origins_.push_back({field.centre + field.radius * field.mesh.vertices[v], int64_t(v)});
  std::sort(sorted_origins_.begin(), sorted_origins_.end(),
            [](const auto& a, const auto& b) { return origin_less(a.first, b.first); });
}

int64_t ReplaySource::find_vertex(const glm::dvec3& origin) const {
  auto it = std::lower_bound(sorted_origins_.begin(), sorted_origins_.end(), origin,
                             [](const auto& a, const glm::dvec3& o) { return origin_less(a.first, o); });
  if (it == sorted_origins_.end() || it->first != origin) return -1;
  return it->second;
}

void ReplaySource::sample(std::span<const Ray> rays, std::span<RaySample> out) const {
  const size_t D = field_.directions.size();
  const int64_t v = rays.empty() ? -1 : find_vertex(rays[0].origin);
  bool replay = v >= 0 && rays.size() == D && out.size() == D;
  for (size_t i = 0; replay && i < D; ++i)
    replay = rays[i].origin == rays[0].origin && rays[i].direction == field_.directions[i];
  if (!replay) {
    fallback_.sample(rays, out);
    return;
  }
  const uint8_t* px = field_.sphere_samples(v);
  for (size_t i = 0; i < D; ++i, px += 4) {
    RaySample s;
    s.covered = px[3] != 0;
    if (s.covered) {
      // code / 255 gives the same code back through to_u8.
      s.r = float(px[0]) / 255.0f;
      s.g = float(px[1]) / 255.0f;
      s.b = float(px[2]) / 255.0f;
      s.a = 1.0f;
      s.source = 0;
    }
    out[i] = s;
  }
}

FieldGeometry field_geometry(const SampledField& field) {
  FieldGeometry g;
  g.unit_vertices = field.mesh.vertices;
  g.triangles = field.mesh.triangles;
  g.centre = field.centre;
  g.radius = field.radius;
  return g;
}

std::unique_ptr<VertexColourSource> make_raw_source(const SampledField& field, int threads) {
  return std::make_unique<RawColourSource>(field, threads);
}

UnitTiling unit_tiling(const DirectionalSphere& sphere) {
  UnitTiling t;
  t.spheres_per_unit = int(std::max<int64_t>(1, 16384 / sphere.cell_count()));
  t.columns = std::max(1, std::min(t.spheres_per_unit, 128 / sphere.width()));
  t.width = t.columns * sphere.width();
  t.height = ((t.spheres_per_unit + t.columns - 1) / t.columns) * sphere.height();
  return t;
}

StatusOr<CodedBaseline> make_zstd_source(const SampledField& field, int zstd_level, int threads) {
  const auto t0 = std::chrono::steady_clock::now();
  const int per_unit = unit_tiling(field.sphere).spheres_per_unit;
  const int64_t n = unit_count(field, per_unit);
  std::vector<std::vector<uint8_t>> units(static_cast<size_t>(n));
  std::vector<uint8_t> failed(static_cast<size_t>(n), 0);
  parallel_for(0, n, [&](int64_t u) {
    const std::vector<uint8_t> raw = unit_raw(field, u, per_unit);
    std::vector<uint8_t>& out = units[size_t(u)];
    out.resize(ZSTD_compressBound(raw.size()));
    const size_t size = ZSTD_compress(out.data(), out.size(), raw.data(), raw.size(), zstd_level);
    if (ZSTD_isError(size)) failed[size_t(u)] = 1;
    else out.resize(size);
  }, threads);
  if (std::find(failed.begin(), failed.end(), 1) != failed.end())
    return Status(ErrorCode::kInternal, "zstd baseline: compression failed");
  CodedBaseline b;
  b.bytes = coded_bytes(units);
  b.encode_seconds = seconds_since(t0);
  b.source = std::make_unique<ZstdColourSource>(field, std::move(units), per_unit, threads);
  return b;
}

StatusOr<CodedBaseline> make_jpeg_source(const SampledField& field, int quality, int threads) {
  if (quality < 1 || quality > 100) return InvalidArgument("jpeg quality must be 1..100");
  const auto t0 = std::chrono::steady_clock::now();
  SLF_ASSIGN_OR_RETURN(auto units, jpeg_units(field, quality, threads));
  CodedBaseline b;
  b.bytes = coded_bytes(units);
  b.encode_seconds = seconds_since(t0);
  b.source = std::make_unique<JpegColourSource>(field, std::move(units), unit_tiling(field.sphere), threads);
  return b;
}

StatusOr<int> jpeg_quality_for_size(const SampledField& field, uint64_t target_bytes, int threads) {
  auto size_at = [&](int q) -> StatusOr<uint64_t> {
    SLF_ASSIGN_OR_RETURN(auto units, jpeg_units(field, q, threads));
    return coded_bytes(units);
  };
  int lo = 1, hi = 100;
  while (hi - lo > 1) {
    const int mid = (lo + hi) / 2;
    SLF_ASSIGN_OR_RETURN(uint64_t s, size_at(mid));
    if (s <= target_bytes) lo = mid;
    else hi = mid;
  }
  SLF_ASSIGN_OR_RETURN(uint64_t s_lo, size_at(lo));
  SLF_ASSIGN_OR_RETURN(uint64_t s_hi, size_at(hi));
  const auto dist = [&](uint64_t s) { return s > target_bytes ? s - target_bytes : target_bytes - s; };
  return dist(s_hi) < dist(s_lo) ? hi : lo;
}

}  // namespace slf::bench
