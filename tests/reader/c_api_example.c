/* Reads an .slf file through the C API: c_api_example FILE.slf. Exits non-zero on any
 * unexpected result, so it doubles as a test (in-tree and against the installed package). */
#include <slf.h>

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define CHECK(cond)                                                              \
  do {                                                                           \
    if (!(cond)) {                                                               \
      fprintf(stderr, "%s:%d: check failed: %s (%s)\n", __FILE__, __LINE__, #cond, \
              slf_last_error_message());                                         \
      return 1;                                                                  \
    }                                                                            \
  } while (0)

static int read_with(const char* path, int mode) {
  slf_open_options options;
  slf_field* field = NULL;
  slf_field_description info;
  slf_cursor* cursor = NULL;
  const double omega[3] = {0.2, -0.3, -1.0};
  const double p[3] = {0.3, 1.1, -0.4};
  uint8_t rgba[4], ray[4];
  uint8_t* batch;
  uint8_t* sphere;
  uint64_t v, vertices = 0, triangles = 0;
  float* positions;
  uint32_t* indices;
  const char* value = NULL;
  slf_proxy_info proxy;
  float* proxy_vertices;
  uint32_t* proxy_triangles;

  slf_open_options_init(&options);
  options.mode = mode;
  CHECK(slf_open(path, &options, &field) == SLF_OK);
  memset(&info, 0, sizeof info);
  info.struct_size = sizeof info;
  CHECK(slf_field_description_get(field, &info) == SLF_OK);
  {
    /* The names before 1.1 still work (deprecated, for one release). */
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wdeprecated-declarations"
    slf_field_info old;
    memset(&old, 0, sizeof old);
    old.struct_size = sizeof old;
    CHECK(slf_field_info_get(field, &old) == SLF_OK);
#pragma GCC diagnostic pop
    CHECK(memcmp(&old, &info, sizeof info) == 0);
  }
  CHECK(info.version_major == 1 && info.vertex_count > 0 && info.channels >= 3);
  printf("%s: v%u.%u, %llu vertices, %llu units, level %d (%d x %d), alpha %.4f, ratio %.2f\n", path,
         (unsigned)info.version_major, (unsigned)info.version_minor, (unsigned long long)info.vertex_count,
         (unsigned long long)info.unit_count, info.directional_level, info.directional_width,
         info.directional_height, info.stated_alpha, info.stated_ratio);

  CHECK(slf_cursor_create(field, &cursor) == SLF_OK);
  batch = (uint8_t*)malloc(4 * info.vertex_count);
  CHECK(batch != NULL);
  CHECK(slf_lookup_batch(field, cursor, omega, 0, info.vertex_count, SLF_FILTER_INTERPOLATED, batch) == SLF_OK);
  for (v = 0; v < info.vertex_count; ++v) {
    CHECK(slf_lookup(field, NULL, v, omega, SLF_FILTER_INTERPOLATED, rgba) == SLF_OK);
    CHECK(memcmp(rgba, batch + 4 * v, 4) == 0);
  }
  CHECK(slf_ray(field, cursor, p, omega, SLF_FILTER_NEAREST, ray) == SLF_OK);
  sphere = (uint8_t*)malloc((size_t)info.directional_width * info.directional_height * info.channels);
  CHECK(sphere != NULL);
  CHECK(slf_decode_sphere(field, 0, sphere, (size_t)info.directional_width * info.directional_height * info.channels) == SLF_OK);

  CHECK(slf_mesh_counts(field, &vertices, &triangles) == SLF_OK);
  CHECK(vertices == info.vertex_count && triangles >= 4);
  positions = (float*)malloc(sizeof(float) * 3 * vertices);
  indices = (uint32_t*)malloc(sizeof(uint32_t) * 3 * triangles);
  CHECK(positions && indices);
  CHECK(slf_mesh(field, SLF_FRAME_WORLD, positions, vertices, indices, triangles) == SLF_OK);
  CHECK(slf_mesh(field, SLF_FRAME_WORLD, positions, vertices - 1, NULL, 0) == SLF_ERROR_INVALID_ARGUMENT);

  /* The sample's depth proxy: ask for the counts, then copy. */
  memset(&proxy, 0, sizeof proxy);
  proxy.struct_size = sizeof proxy;
  CHECK(slf_field_proxy(field, &proxy, SLF_FRAME_WORLD, NULL, 0, NULL, 0) == SLF_OK);
  CHECK(proxy.present == 1 && proxy.origin == SLF_PROXY_USER && proxy.vertex_count == 4 && proxy.triangle_count == 4);
  proxy_vertices = (float*)malloc(sizeof(float) * 3 * proxy.vertex_count);
  proxy_triangles = (uint32_t*)malloc(sizeof(uint32_t) * 3 * proxy.triangle_count);
  CHECK(proxy_vertices && proxy_triangles);
  CHECK(slf_field_proxy(field, &proxy, SLF_FRAME_MODEL, proxy_vertices, proxy.vertex_count, proxy_triangles,
                        proxy.triangle_count) == SLF_OK);
  CHECK(proxy_vertices[0] == 1.0f && proxy_vertices[11] == 1.2f && proxy_triangles[0] == 0);
  CHECK(slf_field_proxy(field, &proxy, SLF_FRAME_MODEL, proxy_vertices, 3, NULL, 0) == SLF_ERROR_INVALID_ARGUMENT);
  free(proxy_vertices);
  free(proxy_triangles);

  /* Depth correction: the ray straight down the z axis meets the proxy's apex (0, 0, 1.2). */
  {
    const double eye[3] = {0.0, 0.0, 10.0}, down[3] = {0.0, 0.0, -1.0}, top[3] = {0.0, 0.0, 2.0};
    slf_proxy_hit hit;
    slf_ray_through_info through;
    uint8_t sharp[4];
    memset(&hit, 0, sizeof hit);
    hit.struct_size = sizeof hit;
    memset(&through, 0, sizeof through);
    through.struct_size = sizeof through;
    CHECK(slf_proxy_intersect(field, eye, down, &hit) == SLF_OK);
    CHECK(hit.hit == 1 && hit.point[2] > 1.19 && hit.point[2] < 1.21);
    CHECK(slf_ray_through(field, cursor, top, down, hit.point, SLF_FILTER_NEAREST, 1, sharp, &through) == SLF_OK);
    CHECK(through.vertices >= 1 && through.fell_back == 0);
  }

  /* The batched calls equal the single ones, item by item. */
  {
    enum { kItems = 64 };
    double omegas[3 * kItems], points[3 * kItems], xs[3 * kItems];
    uint64_t which[kItems];
    uint8_t got[4 * kItems], fell[kItems], hits[kItems], one[4];
    double t[kItems];
    int i, k;
    for (i = 0; i < kItems; ++i) {
      which[i] = (uint64_t)(i * 7) % info.vertex_count;
      for (k = 0; k < 3; ++k) {
        omegas[3 * i + k] = (k == 2 ? -1.0 : 0.02 * (double)(i % 9 - 4 + k));
        points[3 * i + k] = (k == 2 ? 1.9 : 0.03 * (double)(i % 5 - 2 - k));
        xs[3 * i + k] = (k == 2 ? 0.5 : 0.0);
      }
    }
    CHECK(slf_lookup_pairs(field, cursor, kItems, which, omegas, SLF_FILTER_INTERPOLATED, got) == SLF_OK);
    for (i = 0; i < kItems; ++i) {
      CHECK(slf_lookup(field, NULL, which[i], omegas + 3 * i, SLF_FILTER_INTERPOLATED, one) == SLF_OK);
      CHECK(memcmp(one, got + 4 * i, 4) == 0);
    }
    CHECK(slf_ray_batch(field, cursor, kItems, points, omegas, SLF_FILTER_NEAREST, got) == SLF_OK);
    for (i = 0; i < kItems; ++i) {
      CHECK(slf_ray(field, NULL, points + 3 * i, omegas + 3 * i, SLF_FILTER_NEAREST, one) == SLF_OK);
      CHECK(memcmp(one, got + 4 * i, 4) == 0);
    }
    CHECK(slf_ray_through_batch(field, cursor, kItems, points, omegas, xs, SLF_FILTER_NEAREST, 1, got, fell) == SLF_OK);
    for (i = 0; i < kItems; ++i) {
      CHECK(slf_ray_through(field, NULL, points + 3 * i, omegas + 3 * i, xs + 3 * i, SLF_FILTER_NEAREST, 1, one, NULL) ==
            SLF_OK);
      CHECK(memcmp(one, got + 4 * i, 4) == 0);
    }
    CHECK(slf_proxy_intersect_batch(field, kItems, points, omegas, hits, t, NULL, NULL) == SLF_OK);
    for (i = 0; i < kItems; ++i) CHECK(hits[i] == 1 && t[i] > 0.0);  /* all start above the apex, heading down */
  }

  CHECK(slf_metadata_count(field) >= 1);
  CHECK(slf_metadata_get(field, "creator", &value) == SLF_OK && value && strlen(value) > 0);
  CHECK(slf_metadata_get(field, "no such key", &value) == SLF_ERROR_NOT_FOUND);

  /* Errors are values with messages. */
  CHECK(slf_lookup(field, cursor, info.vertex_count, omega, SLF_FILTER_NEAREST, rgba) == SLF_ERROR_OUT_OF_RANGE);
  CHECK(strlen(slf_last_error_message()) > 0);
  CHECK(strcmp(slf_error_name(SLF_ERROR_OUT_OF_RANGE), "") != 0);
  {
    const double zero[3] = {0, 0, 0};
    CHECK(slf_lookup(field, cursor, 0, zero, SLF_FILTER_NEAREST, rgba) == SLF_ERROR_INVALID_ARGUMENT);
  }
  printf("  vertex 0 towards (0.2, -0.3, -1): %u %u %u; ray: %u %u %u; creator: %s\n", batch[0], batch[1],
         batch[2], ray[0], ray[1], ray[2], value ? value : "");

  free(positions);
  free(indices);
  free(sphere);
  free(batch);
  slf_cursor_destroy(cursor);
  slf_close(field);
  return 0;
}

int main(int argc, char** argv) {
  slf_field* field = NULL;
  if (argc != 2) {
    fprintf(stderr, "usage: %s FILE.slf\n", argv[0]);
    return 2;
  }
  if (read_with(argv[1], SLF_OPEN_MMAP) != 0 || read_with(argv[1], SLF_OPEN_PREAD) != 0) return 1;
  CHECK(slf_open("/nonexistent/x.slf", NULL, &field) == SLF_ERROR_IO && field == NULL);
  CHECK(strstr(slf_last_error_message(), "x.slf") != NULL);
  printf("ok\n");
  return 0;
}
