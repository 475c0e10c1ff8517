/* The slf C API: read spherical light field (.slf) files from C, Python (ctypes), game
 * engines. Opaque handles, size-tagged option and info structs (set struct_size first), and
 * error codes with messages. All functions are thread-safe on one slf_field, provided each
 * thread uses its own slf_cursor (or none). Format: spec/slf.md. */
#ifndef SLF_H_
#define SLF_H_

#include <stddef.h>
#include <stdint.h>
#include "slf/export.h" /* SLF_API: what the shared library exports */

#ifdef __cplusplus
extern "C" {
#endif

#define SLF_VERSION_MAJOR 1
#define SLF_VERSION_MINOR 0

/* Stable values (they equal slf::ErrorCode). */
typedef enum slf_error {
  SLF_OK = 0,
  SLF_ERROR_INVALID_ARGUMENT = 1,
  SLF_ERROR_IO = 2,
  SLF_ERROR_FORMAT = 3,
  SLF_ERROR_UNSUPPORTED = 4,
  SLF_ERROR_LIMIT_EXCEEDED = 5,
  SLF_ERROR_OUT_OF_RANGE = 6,
  SLF_ERROR_CHECKSUM = 7,
  SLF_ERROR_TRUNCATED = 8,
  SLF_ERROR_NOT_FOUND = 9,
  SLF_ERROR_INTERNAL = 10
} slf_error;

typedef enum slf_open_mode { SLF_OPEN_MMAP = 0, SLF_OPEN_PREAD = 1 } slf_open_mode;
typedef enum slf_filter { SLF_FILTER_NEAREST = 0, SLF_FILTER_INTERPOLATED = 1 } slf_filter;
typedef enum slf_frame { SLF_FRAME_NORMALISED = 0, SLF_FRAME_MODEL = 1, SLF_FRAME_WORLD = 2 } slf_frame;
/* Where a depth proxy came from (they equal slf::ProxyOrigin). */
typedef enum slf_proxy_origin {
  SLF_PROXY_UNSPECIFIED = 0,
  SLF_PROXY_VISUAL_HULL = 1,           /* carved from silhouettes */
  SLF_PROXY_PHOTO_CONSISTENT_HULL = 2, /* a visual hull refined by photo-consistency */
  SLF_PROXY_USER = 3,                  /* given by the user */
  SLF_PROXY_SCENE_SURFACE = 4          /* the scene's own surface */
} slf_proxy_origin;

typedef struct slf_field slf_field;   /* an open file */
typedef struct slf_cursor slf_cursor; /* incremental-decoding state; one per thread */

typedef struct slf_open_options {
  size_t struct_size; /* sizeof(slf_open_options) */
  int mode;           /* slf_open_mode */
  int verify_checksums; /* non-zero: check chunk CRCs (default 1) */
  int eager;          /* non-zero: load and check everything during slf_open (default 0) */
  /* The limits: the fields of slf::Limits (include/slf/limits.h), which gives their meaning
   * and defaults; slf_open_options_init fills them in. */
  uint64_t max_memory_bytes;
  uint64_t max_chunk_bytes;
  uint64_t max_vertices;
  uint64_t max_units;
  uint64_t max_triangles;
  uint32_t max_chunks;
  uint32_t max_metadata_entries;
  uint64_t max_proxy_vertices; /* of the depth proxy */
  uint64_t max_proxy_triangles;
} slf_open_options;

/* Fills the defaults (and struct_size). */
SLF_API void slf_open_options_init(slf_open_options* options);

/* The field description (spec/slf.md section 5; C++ slf::FieldDescription), with the file's
 * version and size and each directional sphere's width and height. */
typedef struct slf_field_description {
  size_t struct_size; /* sizeof(slf_field_description); fields past it are not written */
  uint16_t version_major, version_minor;
  uint64_t file_size;
  uint64_t vertex_count;
  uint64_t unit_count;
  int positional_kind;  /* 0 generated, 1 explicit mesh */
  int positional_base;  /* 0 octahedron, 1 icosahedron, 2 bipyramid16 */
  int positional_level;
  int directional_level;
  int directional_map;  /* 0 octahedral, 1 equal-area */
  int directional_width, directional_height; /* samples per sphere: width x height */
  int group_size;
  int vq;
  int channels;         /* 3 or 4 */
  int colour_space;     /* 0 sRGB-encoded, 1 linear */
  int alpha_mode;       /* 0 none, 1 straight, 2 premultiplied */
  double centre[3];
  double radius;
  double world_transform[16]; /* row-major */
  double stated_alpha, stated_beta, stated_ratio;
} slf_field_description;
/* Deprecated: the name before 1.1, kept for one release. */
typedef slf_field_description slf_field_info SLF_DEPRECATED("use slf_field_description");

/* Opens `path`. options may be NULL (defaults). On failure *out is NULL and
 * slf_last_error_message() describes the problem. */
SLF_API slf_error slf_open(const char* path, const slf_open_options* options, slf_field** out);
SLF_API void slf_close(slf_field* field);

/* The message of the last failed call on this thread ("" if none). Valid until the next
 * failing call on the same thread. */
SLF_API const char* slf_last_error_message(void);
/* A short name for a code, e.g. "format error". */
SLF_API const char* slf_error_name(slf_error code);

SLF_API slf_error slf_field_description_get(const slf_field* field, slf_field_description* info);
/* Deprecated: the name before 1.1 (the same call), kept for one release. */
SLF_API slf_error slf_field_info_get(const slf_field* field, slf_field_description* info)
    SLF_DEPRECATED("use slf_field_description_get");

/* A cursor's bytes (vertex count x 152) count against max_memory_bytes until
 * slf_cursor_destroy: SLF_ERROR_LIMIT_EXCEEDED (and *out NULL) if they do not fit. Its first
 * interpolated lookup adds vertex count x 276 (a memo of decoded blocks) when that fits, and
 * goes on without it, to the same colours, when it does not. */
SLF_API slf_error slf_cursor_create(const slf_field* field, slf_cursor** out);
SLF_API void slf_cursor_destroy(slf_cursor* cursor);

/* omega: the viewing ray's direction in the model frame's axes (spec/slf.md 5.2).
 * rgba receives 4 bytes (alpha 255 for RGB fields). cursor may be NULL. */
SLF_API slf_error slf_lookup(const slf_field* field, slf_cursor* cursor, uint64_t vertex,
                     const double omega[3], int filter, uint8_t rgba[4]);
/* Vertices first .. first + count - 1 at one direction; rgba receives 4 * count bytes. */
SLF_API slf_error slf_lookup_batch(const slf_field* field, slf_cursor* cursor, const double omega[3],
                           uint64_t first, uint64_t count, int filter, uint8_t* rgba);
/* A ray through the model-frame point p (not the centre) along omega. */
SLF_API slf_error slf_ray(const slf_field* field, slf_cursor* cursor, const double p[3],
                  const double omega[3], int filter, uint8_t rgba[4]);
/* The vertex's directional sphere, height rows of width samples of `channels` bytes;
 * out_size must be at least width * height * channels. */
SLF_API slf_error slf_decode_sphere(const slf_field* field, uint64_t vertex, uint8_t* out, size_t out_size);

SLF_API slf_error slf_mesh_counts(const slf_field* field, uint64_t* vertex_count, uint64_t* triangle_count);
/* Copies the mesh: vertices (3 floats each, in `frame`) and triangles (3 indices each, counter-
 * clockwise seen from outside). Either pointer may be NULL; capacities are in elements. */
SLF_API slf_error slf_mesh(const slf_field* field, int frame, float* vertices, uint64_t vertex_capacity,
                   uint32_t* triangles, uint64_t triangle_capacity);

typedef struct slf_proxy_info {
  size_t struct_size; /* sizeof(slf_proxy_info); fields past it are not written */
  int present;        /* 0: the file has no depth proxy (counts 0, nothing copied) */
  int origin;         /* slf_proxy_origin */
  int encoding;       /* as stored: 0 raw, 1 Draco */
  uint64_t vertex_count;
  uint64_t triangle_count;
} slf_proxy_info;

/* The depth proxy (spec/slf.md section 11), loaded and checked on the first call. Fills info
 * (also when a capacity is too small), then copies the vertices (3 floats each, in `frame`;
 * the stored vertices are SLF_FRAME_MODEL) and the triangles (3 indices each, counter-
 * clockwise seen from outside). Either pointer may be NULL; capacities are in elements. Call
 * with both NULL to learn the counts. */
SLF_API slf_error slf_field_proxy(const slf_field* field, slf_proxy_info* info, int frame, float* vertices,
                          uint64_t vertex_capacity, uint32_t* triangles, uint64_t triangle_capacity);

/* Depth-corrected rendering (spec/viewer.md). The first point (t > 0) where the model-frame
 * ray origin + t * direction meets the file's depth proxy. */
typedef struct slf_proxy_hit {
  size_t struct_size; /* sizeof(slf_proxy_hit); fields past it are not written */
  int hit;            /* 0: the ray misses the proxy, or the file has none (rest 0) */
  double t;           /* along direction as given (not normalised) */
  double point[3];    /* model frame */
  uint64_t triangle;  /* index in the proxy's canonical triangle order */
} slf_proxy_hit;
SLF_API slf_error slf_proxy_intersect(const slf_field* field, const double origin[3], const double direction[3],
                              slf_proxy_hit* hit);
typedef struct slf_ray_through_info {
  size_t struct_size; /* sizeof(slf_ray_through_info); fields past it are not written */
  int vertices;       /* of p's positional triangle, those with non-zero weight */
  int occluded;       /* of those, dropped: the proxy blocks their segment to x */
  int fell_back;      /* non-zero: all occluded, the result is slf_ray(p, omega) */
} slf_ray_through_info;
/* slf_ray for a ray along omega through p that sees the model-frame surface point x: each
 * vertex of p's triangle looks up the direction of its line through x. occlusion non-zero:
 * vertices whose segment to x the file's proxy blocks drop out (no proxy: none drop). info
 * may be NULL. */
SLF_API slf_error slf_ray_through(const slf_field* field, slf_cursor* cursor, const double p[3], const double omega[3],
                          const double x[3], int filter, int occlusion, uint8_t rgba[4],
                          slf_ray_through_info* info);
/* Batched forms for renderers and bindings (Python's numpy calls): count independent items,
 * arrays packed (3 doubles per point or direction, 4 bytes of rgba per item), the work of
 * count single calls without their per-call overhead. On failure the message names the item
 * at fault; the outputs of the items before it are written, the rest are unspecified. */
/* (vertices[i], omegas[3i..3i+2]) pairs, e.g. a perspective view of vertex colours. */
SLF_API slf_error slf_lookup_pairs(const slf_field* field, slf_cursor* cursor, uint64_t count, const uint64_t* vertices,
                           const double* omegas, int filter, uint8_t* rgba);
/* slf_ray for each (points[i], omegas[i]). */
SLF_API slf_error slf_ray_batch(const slf_field* field, slf_cursor* cursor, uint64_t count, const double* points,
                        const double* omegas, int filter, uint8_t* rgba);
/* slf_ray_through for each (points[i], omegas[i], xs[i]). fell_back may be NULL; else it
 * receives count bytes, 1 where every vertex was occluded (slf_ray_through_info.fell_back). */
SLF_API slf_error slf_ray_through_batch(const slf_field* field, slf_cursor* cursor, uint64_t count, const double* points,
                                const double* omegas, const double* xs, int filter, int occlusion, uint8_t* rgba,
                                uint8_t* fell_back);
/* slf_proxy_intersect for each (origins[i], directions[i]). Each output may be NULL: hit
 * (count bytes, 0 or 1), t (count doubles, +infinity on a miss), points (3 doubles each, NaN
 * on a miss), triangles (count indices, UINT64_MAX on a miss). */
SLF_API slf_error slf_proxy_intersect_batch(const slf_field* field, uint64_t count, const double* origins,
                                    const double* directions, uint8_t* hit, double* t, double* points,
                                    uint64_t* triangles);

SLF_API uint64_t slf_metadata_count(const slf_field* field);
/* Entry i in key order; the strings live as long as the field. */
SLF_API slf_error slf_metadata_at(const slf_field* field, uint64_t index, const char** key, const char** value);
/* SLF_ERROR_NOT_FOUND if the key is absent. */
SLF_API slf_error slf_metadata_get(const slf_field* field, const char* key, const char** value);

#ifdef __cplusplus
}
#endif

#endif /* SLF_H_ */
