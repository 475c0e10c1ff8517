// GL calls go to whatever library provides them (libOSMesa for the offscreen viewer).
#define GL_GLEXT_PROTOTYPES 1
#include <GL/gl.h>
#include <GL/glext.h>

#include "viewer/gpu_depth_corrected.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <string>
#include <vector>

#include <glm/geometric.hpp>
#include <glm/mat4x4.hpp>

#include "format/core/parallel.h"
#include "slf/advanced.h"
#include "viewer/gpu_depth_correct_shader.h"

namespace slf {
namespace {

Status gl_status(const char* what) { return gl_error_status("GPU depth correction", what); }

// Binding of buffers_[i] in the shader.
constexpr int kFirstBinding = 3;
enum Buffer { kParams, kUnitVertices, kLocator, kNodes, kLeaves, kRing, kCandidates, kCentres, kPixels, kCounters };
constexpr int kBufferCount = 10;
constexpr int kParamCount = 32;

// Every directional cell's candidate cells for both radii (kNearestRays), as the shader reads
// them: a header of (offset, count) pairs per cell and radius, then the packed cells.
struct CandidateTable {
  std::vector<uint32_t> words;
  std::vector<double> centres;
  size_t most = 1;
};

CandidateTable candidate_table(const DirectionalSphere& sphere) {
  const int width = sphere.width(), height = sphere.height();
  const size_t cells = size_t(width) * size_t(height);
  const double cell_angle = mean_cell_angle(sphere);
  std::vector<CandidateCells> found(cells * 2);
  // A pure function of the cell: the table is the same for any thread count.
  parallel_for(0, int64_t(cells), [&](int64_t i) {
    const Cell c{int(i / width), int(i % width)};
    found[size_t(i) * 2] = candidate_cells(sphere, c, cell_angle, kSelectionRadius);
    found[size_t(i) * 2 + 1] = candidate_cells(sphere, c, cell_angle, kMissSelectionRadius);
  });
  CandidateTable t;
  t.words.assign(cells * 4, 0);
  uint32_t at = 0;
  for (size_t k = 0; k < found.size(); ++k) {
    t.words[2 * k] = at;
    t.words[2 * k + 1] = uint32_t(found[k].cells.size());
    t.most = std::max(t.most, found[k].cells.size());
    for (size_t j = 0; j < found[k].cells.size(); ++j) {
      const Cell& c = found[k].cells[j];
      t.words.push_back(uint32_t(c.row) << 16 | uint32_t(c.col));
      const glm::dvec3& u = found[k].centres[j];
      t.centres.insert(t.centres.end(), {u.x, u.y, u.z});
      ++at;
    }
  }
  return t;
}

}  // namespace

StatusOr<std::unique_ptr<GpuDepthCorrectedRenderer>> GpuDepthCorrectedRenderer::Create(RenderBackend& backend,
                                                                                       const Field& field,
                                                                                       const MeshIntersector* proxy) {
  const std::string at = "GPU depth correction of '" + field.file_header().path + "': ";
  const FieldDescription& d = field.description();
  if (d.vertex_count > uint64_t(UINT32_MAX) / 4) return LimitExceeded(at + "too many vertices");
  if (field.sphere_width() >= (1 << 16) || field.sphere_height() >= (1 << 16))
    return LimitExceeded(at + "directional sphere too large for the packed cells");
  std::unique_ptr<GpuDepthCorrectedRenderer> g(new GpuDepthCorrectedRenderer());
  g->backend_ = &backend;
  g->field_ = &field;
  g->proxy_ = proxy;
  SLF_ASSIGN_OR_RETURN(g->decoder_, GpuFieldDecoder::Create(backend, field, {}));  // the units alone
  if (proxy) {
    SLF_ASSIGN_OR_RETURN(g->trust_, proxy_trust(field, proxy));
  }

  SLF_ASSIGN_OR_RETURN(const TriangleMesh* mesh, field.mesh());
  std::vector<double> unit;
  unit.reserve(mesh->vertices.size() * 3);
  for (const glm::dvec3& v : mesh->vertices) unit.insert(unit.end(), {v.x, v.y, v.z});

  SLF_ASSIGN_OR_RETURN(const advanced::PositionalLocatorTables tables, advanced::positional_locator_tables(field));
  std::vector<uint32_t> locator;
  locator.reserve(tables.triangles.size() * 8 + tables.start.size());
  for (size_t t = 0; t < tables.triangles.size(); ++t) {
    const auto& v = tables.triangles[t];
    const auto& n = tables.neighbours[t];
    locator.insert(locator.end(), {v[0], v[1], v[2], n[0], n[1], n[2], tables.orientation[t] > 0 ? 1u : 0u, 0u});
  }
  locator.insert(locator.end(), tables.start.begin(), tables.start.end());
  g->triangles_ = uint32_t(tables.triangles.size());
  g->grid_level_ = tables.grid_level;
  g->max_steps_ = tables.max_steps;

  // What only a proxy's frames read (plain frames need the locator alone): the hierarchy, and
  // for the ray selection the candidate tables and the mesh ring, whose offsets count from the
  // start of the buffer (the V + 1 offsets come first). Placeholders otherwise: GL buffers are
  // not empty.
  MeshIntersector::FlatHierarchy bvh;
  CandidateTable candidates;
  std::vector<uint32_t> ring_words;
  if (proxy) {
    bvh = proxy->flatten();
    candidates = candidate_table(advanced::directional_sphere(field));
    const DepthCorrectedRenderer::Ring ring = DepthCorrectedRenderer::Ring::Build(*mesh);
    ring_words.reserve(ring.first.size() + ring.vertex.size());
    for (uint32_t f : ring.first) ring_words.push_back(f + uint32_t(ring.first.size()));
    ring_words.insert(ring_words.end(), ring.vertex.begin(), ring.vertex.end());
  } else {
    bvh.nodes.assign(8, 0.0);
    bvh.leaves.assign(10, 0.0);
    candidates.words.assign(4, 0);
    candidates.centres.assign(3, 0.0);
    ring_words.assign(1, 0);
  }

  // The same bound as GPU decoding's, over everything uploaded.
  const uint64_t ours = unit.size() * 8 + locator.size() * 4 + bvh.nodes.size() * 8 + bvh.leaves.size() * 8 +
                        ring_words.size() * 4 + candidates.words.size() * 4 + candidates.centres.size() * 8;
  if (g->decoder_->uploaded_bytes() + ours > kMaxGpuFieldBytes)
    return LimitExceeded(at + std::to_string(g->decoder_->uploaded_bytes() + ours) +
                         " bytes to upload with the proxy and the candidate tables, over the limit of " +
                         std::to_string(kMaxGpuFieldBytes));

  SLF_RETURN_IF_ERROR(backend.make_current());
  const std::string main_part =
      "#define MAX_CANDIDATES " + std::to_string(std::max<size_t>(candidates.most, 3)) + "\n" + gpu_shader::kDepthCorrectMain;
  SLF_ASSIGN_OR_RETURN(g->program_, compile_decoding_program(main_part.c_str(), at));
  GLint blocks = 0;
  glGetIntegerv(GL_MAX_COMPUTE_SHADER_STORAGE_BLOCKS, &blocks);
  if (blocks < kFirstBinding + kBufferCount)
    return Unsupported(at + "this GL allows " + std::to_string(blocks) + " storage blocks per compute shader, " +
                       std::to_string(kFirstBinding + kBufferCount) + " needed");
  GLint64 max_block = 0;
  glGetInteger64v(GL_MAX_SHADER_STORAGE_BLOCK_SIZE, &max_block);
  const uint64_t largest = std::max({unit.size() * 8, locator.size() * 4, bvh.nodes.size() * 8, bvh.leaves.size() * 8,
                                     ring_words.size() * 4, candidates.words.size() * 4, candidates.centres.size() * 8});
  if (uint64_t(max_block) < largest)
    return LimitExceeded(at + "a buffer of " + std::to_string(largest) + " bytes exceeds this GL's largest storage block (" +
                         std::to_string(max_block) + ")");
  g->max_block_ = uint64_t(max_block);
  glGenBuffers(kBufferCount, g->buffers_);
  auto upload = [&](Buffer b, const void* data, size_t n) {
    glBindBuffer(GL_SHADER_STORAGE_BUFFER, g->buffers_[b]);
    glBufferData(GL_SHADER_STORAGE_BUFFER, GLsizeiptr(n), data, GL_STATIC_DRAW);
    g->uploaded_bytes_ += n;
  };
  upload(kParams, nullptr, kParamCount * sizeof(double));
  upload(kUnitVertices, unit.data(), unit.size() * sizeof(double));
  upload(kLocator, locator.data(), locator.size() * 4);
  upload(kNodes, bvh.nodes.data(), bvh.nodes.size() * sizeof(double));
  upload(kLeaves, bvh.leaves.data(), bvh.leaves.size() * sizeof(double));
  upload(kRing, ring_words.data(), ring_words.size() * 4);
  upload(kCandidates, candidates.words.data(), candidates.words.size() * 4);
  upload(kCentres, candidates.centres.data(), candidates.centres.size() * sizeof(double));
  upload(kPixels, nullptr, 4);
  upload(kCounters, nullptr, 5 * 4);
  glBindBuffer(GL_SHADER_STORAGE_BUFFER, 0);
  g->uploaded_bytes_ += g->decoder_->uploaded_bytes();
  SLF_RETURN_IF_ERROR(gl_status("uploading the proxy and the positional mesh"));
  return g;
}

GpuDepthCorrectedRenderer::~GpuDepthCorrectedRenderer() {
  if (backend_ && backend_->make_current().ok()) {
    glDeleteBuffers(kBufferCount, buffers_);
    if (program_) glDeleteProgram(program_);
  }
}

StatusOr<RgbaImage> GpuDepthCorrectedRenderer::render(const Camera& camera, const DepthCorrectOptions& options,
                                                      DepthCorrectStats* stats) {
  const auto start = std::chrono::steady_clock::now();
  const FieldDescription& d = field_->description();
  SLF_ASSIGN_OR_RETURN(const glm::dmat4 model_from_world, depth_correct_model_from_world(d, camera, options));
  const Camera::Frame f = camera.frame();
  const glm::dvec3 eye = glm::dvec3(model_from_world * glm::dvec4(f.eye, 1.0));
  const MeshIntersector* proxy = trust_.rejected && !options.use_rejected_proxy ? nullptr : proxy_;
  const int mode = !proxy ? 0 : options.mode == DepthCorrectMode::kNearestRays ? 2 : 1;
  const bool select_misses = mode == 2 && options.occlusion && options.select_misses.value_or(trust_.exact);
  const glm::dvec3 forward = glm::dvec3(model_from_world * glm::dvec4(f.forward, 0.0));
  const glm::dvec3 right = glm::dvec3(model_from_world * glm::dvec4(f.right, 0.0));
  const glm::dvec3 up = glm::dvec3(model_from_world * glm::dvec4(f.up, 0.0));
  const double th = std::tan(glm::radians(camera.fov_y_deg) * 0.5), hh = camera.ortho_height * 0.5;
  const float bg_a = options.background[3];
  double params[kParamCount] = {};
  const double values[] = {d.centre.x, d.centre.y, d.centre.z, d.radius, eye.x, eye.y, eye.z,
                           forward.x, forward.y, forward.z, right.x, right.y, right.z, up.x, up.y, up.z};
  std::copy(std::begin(values), std::end(values), params);
  params[18] = th * camera.aspect();
  params[19] = th;
  params[20] = hh * camera.aspect();
  params[21] = hh;
  params[24] = proxy ? kOcclusionTolerance * proxy->scale() : 0.0;
  params[26] = options.angle_penalty.value_or(trust_.exact ? 0.0 : kAnglePenalty);
  for (int k = 0; k < 3; ++k) params[27 + k] = 255.0 * options.background[size_t(k)] * bg_a;
  params[30] = 255.0 * bg_a;

  SLF_RETURN_IF_ERROR(backend_->make_current());
  const size_t pixels = size_t(camera.width) * size_t(camera.height);
  if (pixels * 4 > max_block_)
    return LimitExceeded("GPU depth correction: a " + std::to_string(camera.width) + "x" + std::to_string(camera.height) +
                         " frame exceeds this GL's largest storage block (" + std::to_string(max_block_) + " bytes)");
  glBindBuffer(GL_SHADER_STORAGE_BUFFER, buffers_[kPixels]);
  if (pixels > pixel_capacity_) {
    glBufferData(GL_SHADER_STORAGE_BUFFER, GLsizeiptr(pixels * 4), nullptr, GL_DYNAMIC_READ);
    pixel_capacity_ = pixels;
  }
  glBindBuffer(GL_SHADER_STORAGE_BUFFER, buffers_[kParams]);
  glBufferSubData(GL_SHADER_STORAGE_BUFFER, 0, sizeof params, params);
  const uint32_t zero[5] = {0, 0, 0, 0, 0};
  glBindBuffer(GL_SHADER_STORAGE_BUFFER, buffers_[kCounters]);
  glBufferSubData(GL_SHADER_STORAGE_BUFFER, 0, sizeof zero, zero);
  glBindBuffer(GL_SHADER_STORAGE_BUFFER, 0);
  for (int b = 0; b < kBufferCount; ++b)
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, GLuint(kFirstBinding + b), buffers_[b]);
  decoder_->use_with_field(program_);
  auto loc = [&](const char* name) { return glGetUniformLocation(program_, name); };
  glUniform1i(loc("u_width"), camera.width);
  glUniform1i(loc("u_height"), camera.height);
  glUniform1i(loc("u_parallel"), camera.projection == Projection::kParallel ? 1 : 0);
  glUniform1i(loc("u_linear"), options.filter == ColourFilter::kInterpolated ? 1 : 0);
  glUniform1i(loc("u_mode"), mode);
  glUniform1i(loc("u_occlusion"), options.occlusion ? 1 : 0);
  glUniform1i(loc("u_select_misses"), select_misses ? 1 : 0);
  glUniform1ui(loc("u_triangles"), triangles_);
  glUniform1i(loc("u_grid_level"), grid_level_);
  glUniform1ui(loc("u_max_steps"), max_steps_);
  glUniform1i(loc("u_sphere_width"), field_->sphere_width());
  glUniform1ui(loc("u_sphere_cells"), GLuint(field_->sphere_width() * field_->sphere_height()));
  glDispatchCompute(GLuint((camera.width + 7) / 8), GLuint((camera.height + 7) / 8), 1);
  glMemoryBarrier(GL_BUFFER_UPDATE_BARRIER_BIT);
  glUseProgram(0);
  for (int b = 0; b < kFirstBinding + kBufferCount; ++b) glBindBufferBase(GL_SHADER_STORAGE_BUFFER, GLuint(b), 0);

  RgbaImage image;
  image.width = camera.width;
  image.height = camera.height;
  image.rgba.resize(pixels * 4);
  glBindBuffer(GL_SHADER_STORAGE_BUFFER, buffers_[kPixels]);
  glGetBufferSubData(GL_SHADER_STORAGE_BUFFER, 0, GLsizeiptr(pixels * 4), image.rgba.data());
  uint32_t counts[5] = {};
  glBindBuffer(GL_SHADER_STORAGE_BUFFER, buffers_[kCounters]);
  glGetBufferSubData(GL_SHADER_STORAGE_BUFFER, 0, sizeof counts, counts);
  glBindBuffer(GL_SHADER_STORAGE_BUFFER, 0);
  SLF_RETURN_IF_ERROR(gl_status("depth-corrected frame"));
  if (stats) {
    *stats = {};
    stats->sphere_pixels = counts[0];
    stats->corrected_pixels = counts[1];
    stats->missed_pixels = counts[2];
    stats->occluded_pixels = counts[3];
    stats->occluded_vertices = counts[4];
    stats->proxy_skipped = proxy_ && !proxy;
    stats->seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  }
  return image;
}

}  // namespace slf
