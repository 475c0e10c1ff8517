// The C API over slf::Field: no exception or C++ type crosses it.
#include "slf.h"

#include <algorithm>
#include <cstring>
#include <initializer_list>
#include <limits>
#include <new>
#include <string>
#include <type_traits>

#include "format/container/field_description.h"  // model_to_world
#include "slf/field.h"

struct slf_field {
  std::unique_ptr<slf::Field> field;
};
struct slf_cursor {
  const slf_field* owner;
  slf::LookupCursor cursor;
};

namespace {

thread_local std::string g_last_error;

slf_error fail(const slf::Status& s) {
  g_last_error = s.to_string();
  return slf_error(int(s.code()));
}
slf_error fail(slf_error code, const char* message) {
  g_last_error = message;
  return code;
}

slf::Filter to_filter(int f) { return f == SLF_FILTER_INTERPOLATED ? slf::Filter::kInterpolated : slf::Filter::kNearest; }

bool valid_filter(int f) { return f == SLF_FILTER_NEAREST || f == SLF_FILTER_INTERPOLATED; }

slf::LookupCursor* cursor_of(const slf_field* field, slf_cursor* c) { return c && c->owner == field ? &c->cursor : nullptr; }

// Which slf_open_options field carries which slf::Limits field, in one list that both
// directions walk (slf_open_options_init writes the defaults out, slf_open reads the caller's
// values in), so that each limit is named once. f(c_field, cpp_field).
template <typename COptions, typename CppLimits, typename F>
void for_each_limit(COptions& c, CppLimits& cpp, F&& f) {
  f(c.max_memory_bytes, cpp.max_memory_bytes);
  f(c.max_chunk_bytes, cpp.max_chunk_bytes);
  f(c.max_vertices, cpp.max_vertices);
  f(c.max_units, cpp.max_units);
  f(c.max_triangles, cpp.max_triangles);
  f(c.max_chunks, cpp.max_chunks);
  f(c.max_metadata_entries, cpp.max_metadata_entries);
  f(c.max_proxy_vertices, cpp.max_proxy_vertices);
  f(c.max_proxy_triangles, cpp.max_proxy_triangles);
}
// Eight 64-bit limits and one 32-bit one (padded): a field added to slf::Limits fails here
// until slf_open_options (at its end, for the struct_size rule) and the list above carry it.
static_assert(sizeof(slf::Limits) == 9 * sizeof(uint64_t), "slf::Limits changed: update for_each_limit");

bool valid_frame(int f) { return f >= SLF_FRAME_NORMALISED && f <= SLF_FRAME_WORLD; }

// Copies a mesh into the caller's buffers (either may be NULL): vertex_at(i) is vertex i in
// the frame asked for.
template <typename VertexAt>
slf_error copy_mesh(const char* fn, uint64_t vertex_count, VertexAt&& vertex_at,
                    const std::vector<std::array<uint32_t, 3>>& tris, float* vertices, uint64_t vertex_capacity,
                    uint32_t* triangles, uint64_t triangle_capacity) {
  if (vertices && vertex_capacity < vertex_count)
    return fail(SLF_ERROR_INVALID_ARGUMENT, (std::string(fn) + ": vertex capacity too small").c_str());
  if (triangles && triangle_capacity < tris.size())
    return fail(SLF_ERROR_INVALID_ARGUMENT, (std::string(fn) + ": triangle capacity too small").c_str());
  if (vertices)
    for (uint64_t i = 0; i < vertex_count; ++i) {
      const glm::dvec3 v = vertex_at(i);
      for (int k = 0; k < 3; ++k) vertices[3 * i + uint64_t(k)] = float(v[k]);
    }
  if (triangles)
    for (size_t i = 0; i < tris.size(); ++i)
      for (int k = 0; k < 3; ++k) triangles[3 * i + size_t(k)] = tris[i][size_t(k)];
  return SLF_OK;
}

template <typename F>
slf_error guarded(F&& body) {
  try {
    return body();
  } catch (const std::bad_alloc&) {
    return fail(SLF_ERROR_LIMIT_EXCEEDED, "out of memory");
  } catch (...) {
    return fail(SLF_ERROR_INTERNAL, "unexpected exception inside slf");
  }
}

// Writes `value` into the caller's struct up to the size it declares.
template <typename T>
bool size_tagged_ok(const T* out) {
  return out->struct_size >= sizeof(size_t) && out->struct_size <= (1u << 16);
}
template <typename T>
void copy_size_tagged(T* out, T value) {
  value.struct_size = std::min(out->struct_size, sizeof value);
  std::memcpy(out, &value, value.struct_size);
}

glm::dvec3 vec3_at(const double* a, uint64_t i) { return {a[3 * i], a[3 * i + 1], a[3 * i + 2]}; }

// The batched calls: checks the arguments every one shares, then runs item(i) -> Status for
// i = 0 .. count - 1, stopping at the first failure with "fn: item i: message".
template <typename Item>
slf_error for_each_item(const char* fn, const slf_field* field, slf_cursor* cursor, uint64_t count, int filter,
                        std::initializer_list<const void*> arrays, Item&& item) {
  const std::string name(fn);
  if (!field) return fail(SLF_ERROR_INVALID_ARGUMENT, (name + ": NULL field").c_str());
  if (count)
    for (const void* a : arrays)
      if (!a) return fail(SLF_ERROR_INVALID_ARGUMENT, (name + ": NULL array").c_str());
  // 4 bytes and 3 doubles an item must be addressable.
  if (count > (uint64_t(1) << 58)) return fail(SLF_ERROR_INVALID_ARGUMENT, (name + ": count too large").c_str());
  if (!valid_filter(filter)) return fail(SLF_ERROR_INVALID_ARGUMENT, (name + ": unknown filter").c_str());
  if (cursor && cursor->owner != field)
    return fail(SLF_ERROR_INVALID_ARGUMENT, (name + ": cursor of another field").c_str());
  return guarded([&] {
    for (uint64_t i = 0; i < count; ++i) {
      slf::Status s = item(i);
      if (!s.ok()) return fail(s.with_context(name + ": item " + std::to_string(i)));
    }
    return SLF_OK;
  });
}

}  // namespace

extern "C" {

void slf_open_options_init(slf_open_options* o) {
  if (!o) return;
  std::memset(o, 0, sizeof *o);
  o->struct_size = sizeof *o;
  o->mode = SLF_OPEN_MMAP;
  o->verify_checksums = 1;
  o->eager = 0;
  const slf::Limits defaults;
  for_each_limit(*o, defaults, [](auto& c, const auto& cpp) { c = std::remove_reference_t<decltype(c)>(cpp); });
}

slf_error slf_open(const char* path, const slf_open_options* options, slf_field** out) {
  if (!out) return fail(SLF_ERROR_INVALID_ARGUMENT, "slf_open: out is NULL");
  *out = nullptr;
  if (!path) return fail(SLF_ERROR_INVALID_ARGUMENT, "slf_open: path is NULL");
  return guarded([&] {
    slf_open_options o;
    slf_open_options_init(&o);
    if (options) {
      if (options->struct_size < offsetof(slf_open_options, max_memory_bytes) || options->struct_size > (1u << 16))
        return fail(SLF_ERROR_INVALID_ARGUMENT, "slf_open: options->struct_size is wrong (call slf_open_options_init)");
      std::memcpy(&o, options, std::min(options->struct_size, sizeof o));
    }
    if (o.mode != SLF_OPEN_MMAP && o.mode != SLF_OPEN_PREAD)
      return fail(SLF_ERROR_INVALID_ARGUMENT, "slf_open: unknown mode");
    slf::OpenOptions opts;
    opts.mode = o.mode == SLF_OPEN_PREAD ? slf::OpenMode::kPread : slf::OpenMode::kMmap;
    opts.verify_checksums = o.verify_checksums != 0;
    opts.eager = o.eager != 0;
    for_each_limit(o, opts.limits, [](const auto& c, auto& cpp) { cpp = c; });
    auto f = slf::Field::Open(path, opts);
    if (!f.ok()) return fail(f.status());
    *out = new slf_field{std::move(*f)};
    return SLF_OK;
  });
}

void slf_close(slf_field* field) { delete field; }

const char* slf_last_error_message(void) { return g_last_error.c_str(); }

const char* slf_error_name(slf_error code) { return slf::error_code_name(slf::ErrorCode(int(code))); }

slf_error slf_field_description_get(const slf_field* field, slf_field_description* info) {
  if (!field || !info) return fail(SLF_ERROR_INVALID_ARGUMENT, "slf_field_description_get: NULL argument");
  if (info->struct_size < sizeof(size_t) || info->struct_size > (1u << 16))
    return fail(SLF_ERROR_INVALID_ARGUMENT, "slf_field_description_get: info->struct_size is wrong");
  const slf::FieldDescription& d = field->field->description();
  const slf::FileHeader& fi = field->field->file_header();
  slf_field_description o;
  std::memset(&o, 0, sizeof o);
  o.struct_size = sizeof o;
  o.version_major = fi.version_major;
  o.version_minor = fi.version_minor;
  o.file_size = fi.file_size;
  o.vertex_count = d.vertex_count;
  o.unit_count = d.unit_count;
  o.positional_kind = int(d.positional_kind);
  o.positional_base = int(d.positional_base);
  o.positional_level = d.positional_level;
  o.directional_level = d.directional_level;
  o.directional_map = int(d.directional_map);
  o.directional_width = field->field->sphere_width();
  o.directional_height = field->field->sphere_height();
  o.group_size = d.group_size;
  o.vq = d.vq ? 1 : 0;
  o.channels = d.channels;
  o.colour_space = int(d.colour_space);
  o.alpha_mode = int(d.alpha_mode);
  for (int i = 0; i < 3; ++i) o.centre[i] = d.centre[i];
  o.radius = d.radius;
  for (int i = 0; i < 16; ++i) o.world_transform[i] = d.world_transform[size_t(i)];
  o.stated_alpha = d.stated_alpha;
  o.stated_beta = d.stated_beta;
  o.stated_ratio = d.stated_ratio;
  const size_t caller_size = info->struct_size;
  std::memcpy(info, &o, std::min(caller_size, sizeof o));
  info->struct_size = std::min(caller_size, sizeof o);
  return SLF_OK;
}

slf_error slf_field_info_get(const slf_field* field, slf_field_description* info) {
  return slf_field_description_get(field, info);
}

slf_error slf_cursor_create(const slf_field* field, slf_cursor** out) {
  if (!field || !out) return fail(SLF_ERROR_INVALID_ARGUMENT, "slf_cursor_create: NULL argument");
  *out = nullptr;
  return guarded([&] {
    slf::LookupCursor cursor(*field->field);
    if (!cursor.status().ok()) return fail(cursor.status().with_context("slf_cursor_create"));
    *out = new slf_cursor{field, std::move(cursor)};
    return SLF_OK;
  });
}

void slf_cursor_destroy(slf_cursor* cursor) { delete cursor; }

slf_error slf_lookup(const slf_field* field, slf_cursor* cursor, uint64_t vertex, const double omega[3],
                     int filter, uint8_t rgba[4]) {
  return slf_lookup_batch(field, cursor, omega, vertex, 1, filter, rgba);
}

slf_error slf_lookup_batch(const slf_field* field, slf_cursor* cursor, const double omega[3], uint64_t first,
                           uint64_t count, int filter, uint8_t* rgba) {
  if (!field || !omega || (!rgba && count)) return fail(SLF_ERROR_INVALID_ARGUMENT, "slf_lookup: NULL argument");
  if (!valid_filter(filter)) return fail(SLF_ERROR_INVALID_ARGUMENT, "slf_lookup: unknown filter");
  if (cursor && cursor->owner != field) return fail(SLF_ERROR_INVALID_ARGUMENT, "slf_lookup: cursor of another field");
  return guarded([&] {
    static_assert(sizeof(slf::Rgba) == 4);
    std::span<slf::Rgba> out(reinterpret_cast<slf::Rgba*>(rgba), size_t(count));
    slf::Status s = field->field->lookup_vertices({omega[0], omega[1], omega[2]}, first, out, to_filter(filter),
                                                  cursor_of(field, cursor));
    return s.ok() ? SLF_OK : fail(s);
  });
}

slf_error slf_ray(const slf_field* field, slf_cursor* cursor, const double p[3], const double omega[3], int filter,
                  uint8_t rgba[4]) {
  if (!field || !p || !omega || !rgba) return fail(SLF_ERROR_INVALID_ARGUMENT, "slf_ray: NULL argument");
  if (!valid_filter(filter)) return fail(SLF_ERROR_INVALID_ARGUMENT, "slf_ray: unknown filter");
  if (cursor && cursor->owner != field) return fail(SLF_ERROR_INVALID_ARGUMENT, "slf_ray: cursor of another field");
  return guarded([&] {
    auto r = field->field->ray({p[0], p[1], p[2]}, {omega[0], omega[1], omega[2]}, to_filter(filter),
                               cursor_of(field, cursor));
    if (!r.ok()) return fail(r.status());
    std::memcpy(rgba, r->data(), 4);
    return SLF_OK;
  });
}

slf_error slf_decode_sphere(const slf_field* field, uint64_t vertex, uint8_t* out, size_t out_size) {
  if (!field || !out) return fail(SLF_ERROR_INVALID_ARGUMENT, "slf_decode_sphere: NULL argument");
  return guarded([&] {
    const size_t need = size_t(field->field->sphere_width()) * size_t(field->field->sphere_height()) *
                        size_t(field->field->channels());
    if (out_size < need) return fail(SLF_ERROR_INVALID_ARGUMENT, "slf_decode_sphere: output buffer too small");
    auto img = field->field->decode_sphere(vertex);
    if (!img.ok()) return fail(img.status());
    std::memcpy(out, img->data(), need);
    return SLF_OK;
  });
}

slf_error slf_mesh_counts(const slf_field* field, uint64_t* vertex_count, uint64_t* triangle_count) {
  if (!field) return fail(SLF_ERROR_INVALID_ARGUMENT, "slf_mesh_counts: NULL field");
  return guarded([&] {
    auto m = field->field->mesh();
    if (!m.ok()) return fail(m.status());
    if (vertex_count) *vertex_count = (*m)->vertices.size();
    if (triangle_count) *triangle_count = (*m)->triangles.size();
    return SLF_OK;
  });
}

slf_error slf_mesh(const slf_field* field, int frame, float* vertices, uint64_t vertex_capacity, uint32_t* triangles,
                   uint64_t triangle_capacity) {
  if (!field) return fail(SLF_ERROR_INVALID_ARGUMENT, "slf_mesh: NULL field");
  if (!valid_frame(frame)) return fail(SLF_ERROR_INVALID_ARGUMENT, "slf_mesh: unknown frame");
  return guarded([&] {
    auto m = field->field->mesh();
    if (!m.ok()) return fail(m.status());
    const slf::TriangleMesh& mesh = **m;
    const slf::FieldDescription& d = field->field->description();
    const auto vertex_at = [&](uint64_t i) {
      const glm::dvec3 model = d.centre + d.radius * mesh.vertices[i];
      return frame == SLF_FRAME_NORMALISED ? mesh.vertices[i]
             : frame == SLF_FRAME_MODEL    ? model
                                           : slf::model_to_world(d, model);
    };
    return copy_mesh("slf_mesh", mesh.vertices.size(), vertex_at, mesh.triangles, vertices, vertex_capacity,
                     triangles, triangle_capacity);
  });
}

slf_error slf_field_proxy(const slf_field* field, slf_proxy_info* info, int frame, float* vertices,
                          uint64_t vertex_capacity, uint32_t* triangles, uint64_t triangle_capacity) {
  if (!field || !info) return fail(SLF_ERROR_INVALID_ARGUMENT, "slf_field_proxy: NULL argument");
  if (info->struct_size < sizeof(size_t) || info->struct_size > (1u << 16))
    return fail(SLF_ERROR_INVALID_ARGUMENT, "slf_field_proxy: info->struct_size is wrong");
  if (!valid_frame(frame)) return fail(SLF_ERROR_INVALID_ARGUMENT, "slf_field_proxy: unknown frame");
  return guarded([&] {
    auto p = field->field->proxy();
    if (!p.ok()) return fail(p.status());
    const slf::ProxyMesh* proxy = *p;
    slf_proxy_info o;
    std::memset(&o, 0, sizeof o);
    o.struct_size = sizeof o;
    if (proxy) {
      o.present = 1;
      o.origin = int(proxy->origin);
      o.encoding = int(proxy->encoding);
      o.vertex_count = proxy->mesh.vertices.size();
      o.triangle_count = proxy->mesh.triangles.size();
    }
    const size_t caller_size = info->struct_size;
    std::memcpy(info, &o, std::min(caller_size, sizeof o));
    info->struct_size = std::min(caller_size, sizeof o);
    if (!proxy) return SLF_OK;
    const slf::FieldDescription& d = field->field->description();
    const auto vertex_at = [&](uint64_t i) {
      const glm::dvec3& model = proxy->mesh.vertices[i];
      return frame == SLF_FRAME_NORMALISED ? (model - d.centre) / d.radius
             : frame == SLF_FRAME_MODEL    ? model
                                           : slf::model_to_world(d, model);
    };
    return copy_mesh("slf_field_proxy", proxy->mesh.vertices.size(), vertex_at, proxy->mesh.triangles, vertices,
                     vertex_capacity, triangles, triangle_capacity);
  });
}

slf_error slf_proxy_intersect(const slf_field* field, const double origin[3], const double direction[3],
                              slf_proxy_hit* hit) {
  if (!field || !origin || !direction || !hit) return fail(SLF_ERROR_INVALID_ARGUMENT, "slf_proxy_intersect: NULL argument");
  if (!size_tagged_ok(hit)) return fail(SLF_ERROR_INVALID_ARGUMENT, "slf_proxy_intersect: hit->struct_size is wrong");
  return guarded([&] {
    auto r = field->field->intersect_proxy({origin[0], origin[1], origin[2]}, {direction[0], direction[1], direction[2]});
    if (!r.ok()) return fail(r.status());
    slf_proxy_hit o;
    std::memset(&o, 0, sizeof o);
    if (*r) {
      o.hit = 1;
      o.t = (*r)->t;
      for (int i = 0; i < 3; ++i) o.point[i] = (*r)->point[i];
      o.triangle = (*r)->triangle;
    }
    copy_size_tagged(hit, o);
    return SLF_OK;
  });
}

slf_error slf_ray_through(const slf_field* field, slf_cursor* cursor, const double p[3], const double omega[3],
                          const double x[3], int filter, int occlusion, uint8_t rgba[4], slf_ray_through_info* info) {
  if (!field || !p || !omega || !x || !rgba) return fail(SLF_ERROR_INVALID_ARGUMENT, "slf_ray_through: NULL argument");
  if (!valid_filter(filter)) return fail(SLF_ERROR_INVALID_ARGUMENT, "slf_ray_through: unknown filter");
  if (cursor && cursor->owner != field) return fail(SLF_ERROR_INVALID_ARGUMENT, "slf_ray_through: cursor of another field");
  if (info && !size_tagged_ok(info)) return fail(SLF_ERROR_INVALID_ARGUMENT, "slf_ray_through: info->struct_size is wrong");
  return guarded([&] {
    const slf::MeshIntersector* occluder = nullptr;
    if (occlusion) {
      auto m = field->field->proxy_intersector();
      if (!m.ok()) return fail(m.status());
      occluder = *m;
    }
    slf::RayThroughInfo ri;
    auto r = field->field->ray_through({p[0], p[1], p[2]}, {omega[0], omega[1], omega[2]}, {x[0], x[1], x[2]},
                                       to_filter(filter), cursor_of(field, cursor), occluder, &ri);
    if (!r.ok()) return fail(r.status());
    std::memcpy(rgba, r->data(), 4);
    if (info) {
      slf_ray_through_info o;
      std::memset(&o, 0, sizeof o);
      o.vertices = ri.vertices;
      o.occluded = ri.occluded;
      o.fell_back = ri.fell_back ? 1 : 0;
      copy_size_tagged(info, o);
    }
    return SLF_OK;
  });
}

slf_error slf_lookup_pairs(const slf_field* field, slf_cursor* cursor, uint64_t count, const uint64_t* vertices,
                           const double* omegas, int filter, uint8_t* rgba) {
  return for_each_item("slf_lookup_pairs", field, cursor, count, filter, {vertices, omegas, rgba}, [&](uint64_t i) {
    auto r = field->field->lookup(vertices[i], vec3_at(omegas, i), to_filter(filter), cursor_of(field, cursor));
    if (r.ok()) std::memcpy(rgba + 4 * i, r->data(), 4);
    return r.status();
  });
}

slf_error slf_ray_batch(const slf_field* field, slf_cursor* cursor, uint64_t count, const double* points,
                        const double* omegas, int filter, uint8_t* rgba) {
  return for_each_item("slf_ray_batch", field, cursor, count, filter, {points, omegas, rgba}, [&](uint64_t i) {
    auto r = field->field->ray(vec3_at(points, i), vec3_at(omegas, i), to_filter(filter), cursor_of(field, cursor));
    if (r.ok()) std::memcpy(rgba + 4 * i, r->data(), 4);
    return r.status();
  });
}

slf_error slf_ray_through_batch(const slf_field* field, slf_cursor* cursor, uint64_t count, const double* points,
                                const double* omegas, const double* xs, int filter, int occlusion, uint8_t* rgba,
                                uint8_t* fell_back) {
  const slf::MeshIntersector* occluder = nullptr;
  if (field && occlusion) {
    slf_error e = guarded([&] {
      auto m = field->field->proxy_intersector();
      if (!m.ok()) return fail(m.status());
      occluder = *m;
      return SLF_OK;
    });
    if (e) return e;
  }
  return for_each_item("slf_ray_through_batch", field, cursor, count, filter, {points, omegas, xs, rgba},
                       [&](uint64_t i) {
                         slf::RayThroughInfo ri;
                         auto r = field->field->ray_through(vec3_at(points, i), vec3_at(omegas, i), vec3_at(xs, i),
                                                            to_filter(filter), cursor_of(field, cursor), occluder, &ri);
                         if (r.ok()) std::memcpy(rgba + 4 * i, r->data(), 4);
                         if (r.ok() && fell_back) fell_back[i] = ri.fell_back ? 1 : 0;
                         return r.status();
                       });
}

slf_error slf_proxy_intersect_batch(const slf_field* field, uint64_t count, const double* origins,
                                    const double* directions, uint8_t* hit, double* t, double* points,
                                    uint64_t* triangles) {
  return for_each_item("slf_proxy_intersect_batch", field, nullptr, count, SLF_FILTER_NEAREST, {origins, directions},
                       [&](uint64_t i) {
                         auto r = field->field->intersect_proxy(vec3_at(origins, i), vec3_at(directions, i));
                         if (!r.ok()) return r.status();
                         const bool h = r->has_value();
                         constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
                         if (hit) hit[i] = h ? 1 : 0;
                         if (t) t[i] = h ? (*r)->t : std::numeric_limits<double>::infinity();
                         if (points)
                           for (int k = 0; k < 3; ++k) points[3 * i + uint64_t(k)] = h ? (*r)->point[k] : kNaN;
                         if (triangles) triangles[i] = h ? (*r)->triangle : std::numeric_limits<uint64_t>::max();
                         return slf::Status::Ok();
                       });
}

uint64_t slf_metadata_count(const slf_field* field) { return field ? field->field->metadata().size() : 0; }

slf_error slf_metadata_at(const slf_field* field, uint64_t index, const char** key, const char** value) {
  if (!field) return fail(SLF_ERROR_INVALID_ARGUMENT, "slf_metadata_at: NULL field");
  const auto& m = field->field->metadata();
  if (index >= m.size()) return fail(SLF_ERROR_OUT_OF_RANGE, "slf_metadata_at: index out of range");
  if (key) *key = m[size_t(index)].first.c_str();
  if (value) *value = m[size_t(index)].second.c_str();
  return SLF_OK;
}

slf_error slf_metadata_get(const slf_field* field, const char* key, const char** value) {
  if (!field || !key) return fail(SLF_ERROR_INVALID_ARGUMENT, "slf_metadata_get: NULL argument");
  for (const auto& [k, v] : field->field->metadata()) {
    if (k == key) {
      if (value) *value = v.c_str();
      return SLF_OK;
    }
  }
  return fail(SLF_ERROR_NOT_FOUND, (std::string("metadata key '") + key + "' not found").c_str());
}

}  // extern "C"
