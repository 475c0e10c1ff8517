// FieldRenderer's CPU half: which triangles and vertices a frame needs, and which directions
// it asks the colour source for, under parallel and perspective projection and under
// transforms (translation, scale, mirroring).
#include <gtest/gtest.h>

#include <set>

#include <glm/geometric.hpp>
#include <glm/gtc/matrix_transform.hpp>

#include "format/geometry/positional_sphere.h"
#include "tests/viewer/viewer_test_util.h"
#include "viewer/field_renderer.h"
#include "viewer/function_colour_source.h"

namespace slf {
namespace {

// Records what the renderer asks for; answers with a colour that encodes the direction.
class RecordingSource final : public VertexColourSource {
 public:
  explicit RecordingSource(int64_t n, bool alpha = false) : n_(n), alpha_(alpha) {}
  int64_t vertex_count() const override { return n_; }
  bool has_alpha() const override { return alpha_; }
  Status colours_for_direction(const glm::dvec3& d, std::span<const uint32_t> vertices,
                               ColourFilter filter, std::span<uint8_t> out) override {
    ++single_calls;
    last_filter = filter;
    directions.assign(vertices.size(), d);
    record(vertices, out);
    return Status::Ok();
  }
  Status colours_for_directions(std::span<const glm::dvec3> ds, std::span<const uint32_t> vertices,
                                ColourFilter filter, std::span<uint8_t> out) override {
    ++multi_calls;
    last_filter = filter;
    directions.assign(ds.begin(), ds.end());
    record(vertices, out);
    return Status::Ok();
  }
  int single_calls = 0, multi_calls = 0;
  ColourFilter last_filter = ColourFilter::kNearest;
  std::vector<uint32_t> vertices;
  std::vector<glm::dvec3> directions;

 private:
  void record(std::span<const uint32_t> vs, std::span<uint8_t> out) {
    vertices.assign(vs.begin(), vs.end());
    for (size_t i = 0; i < vs.size(); ++i) {
      out[i * 4 + 0] = 200;
      out[i * 4 + 1] = 100;
      out[i * 4 + 2] = 50;
      out[i * 4 + 3] = 128;
    }
  }
  int64_t n_;
  bool alpha_;
};

FieldGeometry sphere_geometry(int level) {
  auto mesh = make_positional_sphere(PositionalBase::kOctahedron, level);
  EXPECT_TRUE(mesh.ok());
  FieldGeometry g;
  g.unit_vertices = mesh->vertices;
  g.triangles = mesh->triangles;
  return g;
}

TEST(FieldRenderer, ParallelLooksUpOneDirectionForTheFrontHalf) {
  FieldGeometry g = sphere_geometry(4);
  const size_t n = g.unit_vertices.size();
  RecordingSource source{int64_t(n)};
  auto r = FieldRenderer::Create(g, &source);
  ASSERT_TRUE(r.ok()) << r.status().to_string();
  const Camera cam = viewer_test::small_camera(Projection::kParallel);
  auto stats = r->prepare(cam, ColourFilter::kInterpolated);
  ASSERT_TRUE(stats.ok()) << stats.status().to_string();
  EXPECT_EQ(source.single_calls, 1);
  EXPECT_EQ(source.multi_calls, 0);
  EXPECT_EQ(source.last_filter, ColourFilter::kInterpolated);
  const glm::dvec3 forward = cam.frame().forward;
  for (const auto& d : source.directions) EXPECT_LT(glm::length(d - forward), 1e-12);
  // About half of the triangles face a parallel camera.
  const double fraction = double(stats->front_triangles) / double(g.triangles.size());
  EXPECT_NEAR(fraction, 0.5, 0.05);
  // Every vertex facing the camera clearly is looked up, none facing clearly away, and each
  // looked-up vertex belongs to a front triangle.
  std::set<uint32_t> looked(source.vertices.begin(), source.vertices.end());
  EXPECT_TRUE(std::is_sorted(source.vertices.begin(), source.vertices.end()));
  for (uint32_t v = 0; v < n; ++v) {
    const double facing = glm::dot(g.unit_vertices[v], forward);
    if (facing < -0.1) {
      EXPECT_TRUE(looked.count(v)) << v;
    }
    if (facing > 0.1) {
      EXPECT_FALSE(looked.count(v)) << v;
    }
  }
  auto indices = r->front_indices();
  std::set<uint32_t> used(indices.begin(), indices.end());
  EXPECT_EQ(used, looked);
  // Opaque source: colours pass through with alpha 255.
  const auto colours = r->vertex_colours();
  const uint32_t v0 = source.vertices.front();
  EXPECT_EQ(colours[v0 * 4 + 0], 200);
  EXPECT_EQ(colours[v0 * 4 + 3], 255);
}

TEST(FieldRenderer, PerspectiveLooksUpTheRayThroughEachVertex) {
  FieldGeometry g = sphere_geometry(3);
  RecordingSource source(int64_t(g.unit_vertices.size()), /*alpha=*/true);
  auto r = FieldRenderer::Create(g, &source);
  ASSERT_TRUE(r.ok());
  const Camera cam = viewer_test::small_camera(Projection::kPerspective);
  auto stats = r->prepare(cam, ColourFilter::kNearest);
  ASSERT_TRUE(stats.ok());
  EXPECT_EQ(source.multi_calls, 1);
  ASSERT_EQ(source.directions.size(), source.vertices.size());
  const glm::dvec3 eye = cam.frame().eye;
  for (size_t i = 0; i < source.vertices.size(); ++i) {
    const glm::dvec3 want = glm::normalize(g.unit_vertices[source.vertices[i]] - eye);
    EXPECT_LT(glm::length(source.directions[i] - want), 1e-12);
  }
  // From distance 3.2 a unit sphere shows less than half of itself.
  EXPECT_LT(stats->front_triangles, int64_t(g.triangles.size() / 2));
  // Alpha source: colours are premultiplied for the "over" blend.
  const auto colours = r->vertex_colours();
  const uint32_t v0 = source.vertices.front();
  EXPECT_EQ(colours[v0 * 4 + 0], (200 * 128 + 127) / 255);
  EXPECT_EQ(colours[v0 * 4 + 3], 128);
}

TEST(FieldRenderer, DirectionsAreInFieldSpaceUnderTransforms) {
  FieldGeometry g = sphere_geometry(3);
  g.centre = {0.5, 0, 0};
  g.radius = 2.0;
  // Translate, scale unevenly and mirror x: directions map back through the inverse.
  g.world_from_field = glm::translate(glm::dmat4(1.0), glm::dvec3(10, -3, 2)) *
                       glm::scale(glm::dmat4(1.0), glm::dvec3(-1.5, 1.0, 0.5));
  RecordingSource source(int64_t(g.unit_vertices.size()));
  auto r = FieldRenderer::Create(g, &source);
  ASSERT_TRUE(r.ok());
  Camera cam = viewer_test::small_camera(Projection::kPerspective);
  cam.target = r->world_centre();
  cam.distance = 12;
  auto stats = r->prepare(cam, ColourFilter::kNearest);
  ASSERT_TRUE(stats.ok()) << stats.status().to_string();
  const glm::dmat4 inv = glm::inverse(g.world_from_field);
  const glm::dvec3 eye_field = glm::dvec3(inv * glm::dvec4(cam.frame().eye, 1.0));
  std::set<uint32_t> looked;
  for (size_t i = 0; i < source.vertices.size(); ++i) {
    const glm::dvec3 q = g.centre + g.radius * g.unit_vertices[source.vertices[i]];
    EXPECT_LT(glm::length(source.directions[i] - glm::normalize(q - eye_field)), 1e-9);
    looked.insert(source.vertices[i]);
  }
  // Mirroring must not flip the culling: the half facing the eye in field space is the one used.
  for (uint32_t v = 0; v < g.unit_vertices.size(); ++v) {
    const glm::dvec3 q = g.centre + g.radius * g.unit_vertices[v];
    const double facing = glm::dot(g.unit_vertices[v], glm::normalize(q - eye_field));
    if (facing < -0.3) {
      EXPECT_TRUE(looked.count(v)) << v;
    }
    if (facing > 0.5) {
      EXPECT_FALSE(looked.count(v)) << v;
    }
  }
  EXPECT_GT(stats->front_triangles, 0);
}

TEST(FieldRenderer, RefusesAnEyeInsideTheBoundingSphereAndBadGeometry) {
  FieldGeometry g = sphere_geometry(1);
  RecordingSource source(int64_t(g.unit_vertices.size()));
  auto r = FieldRenderer::Create(g, &source);
  ASSERT_TRUE(r.ok());
  Camera cam = viewer_test::small_camera(Projection::kPerspective);
  cam.distance = 0.9;
  EXPECT_EQ(r->prepare(cam, ColourFilter::kNearest).status().code(), ErrorCode::kInvalidArgument);
  cam.distance = std::nan("");
  EXPECT_FALSE(r->prepare(cam, ColourFilter::kNearest).ok());

  RecordingSource wrong(3);
  EXPECT_FALSE(FieldRenderer::Create(g, &wrong).ok());
  EXPECT_FALSE(FieldRenderer::Create(g, nullptr).ok());
  FieldGeometry singular = g;
  singular.world_from_field[2][2] = 0.0;
  EXPECT_FALSE(FieldRenderer::Create(singular, &source).ok());
  FieldGeometry projective = g;
  projective.world_from_field[0][3] = 0.5;
  EXPECT_FALSE(FieldRenderer::Create(projective, &source).ok());
  FieldGeometry bad_index = g;
  bad_index.triangles[0][1] = uint32_t(g.unit_vertices.size());
  EXPECT_FALSE(FieldRenderer::Create(bad_index, &source).ok());
  FieldGeometry bad_radius = g;
  bad_radius.radius = -1;
  EXPECT_FALSE(FieldRenderer::Create(bad_radius, &source).ok());
  FieldGeometry nan_vertex = g;
  nan_vertex.unit_vertices[2].y = std::nan("");
  EXPECT_FALSE(FieldRenderer::Create(nan_vertex, &source).ok());
}

TEST(FieldRenderer, HandlesThePolesAndOctantPlanes) {
  FieldGeometry g = sphere_geometry(3);
  RecordingSource source(int64_t(g.unit_vertices.size()));
  auto r = FieldRenderer::Create(g, &source);
  ASSERT_TRUE(r.ok());
  for (double elevation : {90.0, -90.0, 0.0, 45.0})
    for (double azimuth : {0.0, 90.0, 180.0, 270.0, 45.0})
      for (Projection p : {Projection::kParallel, Projection::kPerspective}) {
        const Camera cam = viewer_test::small_camera(p, azimuth, elevation);
        auto stats = r->prepare(cam, ColourFilter::kNearest);
        ASSERT_TRUE(stats.ok()) << azimuth << " " << elevation;
        EXPECT_GT(stats->front_triangles, 0);
        for (const auto& d : source.directions) {
          ASSERT_TRUE(std::isfinite(d.x) && std::isfinite(d.y) && std::isfinite(d.z));
          EXPECT_NEAR(glm::length(d), 1.0, 1e-12);
        }
      }
}

TEST(FunctionColourSource, OutputDoesNotDependOnThreadCount) {
  auto sphere = DirectionalSphere::Create(3, DirectionalMap::kOctahedral);
  ASSERT_TRUE(sphere.ok());
  FieldGeometry g = sphere_geometry(4);
  const auto unit = g.unit_vertices;
  auto colour = [&unit](uint32_t v, const glm::dvec3& d) { return test_pattern_colour(unit[v], d); };
  std::vector<uint32_t> vertices(unit.size());
  std::vector<glm::dvec3> directions(unit.size());
  for (uint32_t v = 0; v < vertices.size(); ++v) {
    vertices[v] = v;
    directions[v] = -unit[v] + glm::dvec3(0.3, 0.0, 0.0);
  }
  std::vector<uint8_t> reference;
  for (int threads : {1, 2, 3}) {
    FunctionColourSource source(int64_t(unit.size()), *sphere, false, colour, threads);
    std::vector<uint8_t> out(vertices.size() * 4);
    ASSERT_TRUE(source.colours_for_directions(directions, vertices, ColourFilter::kInterpolated, out).ok());
    if (reference.empty()) reference = out;
    EXPECT_EQ(out, reference) << threads << " threads";
  }
  FunctionColourSource source(int64_t(unit.size()), *sphere, false, colour, 1);
  std::vector<uint8_t> out(8);
  std::vector<uint32_t> two{0, 1};
  std::vector<glm::dvec3> zero{{0, 0, 0}, {1, 0, 0}};
  EXPECT_FALSE(source.colours_for_directions(zero, two, ColourFilter::kNearest, out).ok());
  EXPECT_FALSE(source.colours_for_direction({0, 0, 0}, two, ColourFilter::kNearest, out).ok());
  std::vector<uint32_t> past{uint32_t(unit.size())};
  std::vector<uint8_t> out1(4);
  EXPECT_FALSE(source.colours_for_direction({1, 0, 0}, past, ColourFilter::kNearest, out1).ok());
}

}  // namespace
}  // namespace slf
