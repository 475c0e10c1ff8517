// GL calls go to whatever library provides them (libOSMesa for the offscreen viewer).
#define GL_GLEXT_PROTOTYPES 1
#include <GL/gl.h>
#include <GL/glext.h>

#include "viewer/gpu_decoder.h"

#include <algorithm>
#include <cstring>
#include <string>

#include "slf/advanced.h"
#include "slf/lod.h"
#include "viewer/gpu_decode_shader.h"

namespace slf {
namespace {

Status gl_status(const char* what) { return gl_error_status("GPU decoding", what); }

void append_bytes(std::vector<uint8_t>& out, const uint8_t* p, size_t n) { out.insert(out.end(), p, p + n); }

void pad4(std::vector<uint8_t>& b) {
  while (b.size() % 4) b.push_back(0);
}

}  // namespace

Status gl_error_status(const char* who, const char* what) {
  const GLenum e = glGetError();
  if (e == GL_NO_ERROR) return Status::Ok();
  // Drain the queue so a later call does not report this error again.
  while (glGetError() != GL_NO_ERROR) {
  }
  return Internal(std::string("OpenGL (") + who + "): " + what + ": error " + std::to_string(e));
}

StatusOr<uint32_t> compile_decoding_program(const char* main_part, const std::string& what) {
  const GLuint shader = glCreateShader(GL_COMPUTE_SHADER);
  if (shader == 0) return Unsupported(what + "no compute shaders in this GL context");
  const char* sources[3] = {gpu_shader::kVersion, gpu_shader::kDecodeLibrary, main_part};
  glShaderSource(shader, 3, sources, nullptr);
  glCompileShader(shader);
  GLint ok = 0;
  char log[4096] = {0};
  glGetShaderiv(shader, GL_COMPILE_STATUS, &ok);
  if (!ok) glGetShaderInfoLog(shader, sizeof log - 1, nullptr, log);
  GLuint program = 0;
  if (ok) {
    program = glCreateProgram();
    glAttachShader(program, shader);
    glLinkProgram(program);
    glGetProgramiv(program, GL_LINK_STATUS, &ok);
    if (!ok) glGetProgramInfoLog(program, sizeof log - 1, nullptr, log);
  }
  glDeleteShader(shader);
  if (!ok) {
    if (program) glDeleteProgram(program);
    return Unsupported(what + "compute program does not " + (program ? "link: " : "compile: ") + log);
  }
  return uint32_t(program);
}

StatusOr<std::unique_ptr<GpuFieldDecoder>> GpuFieldDecoder::Create(RenderBackend& backend, const Field& field,
                                                                   std::span<const glm::dvec3> field_positions) {
  const FieldDescription& d = field.description();
  const std::string at = "GPU decoding of '" + field.file_header().path + "': ";
  if (d.directional_map != DirectionalMap::kOctahedral)
    return Unsupported(at + "only the octahedral directional map (the equal-area map needs double atan2)");
  // No positions: the units alone, for another program (use_with_field); decode() refuses.
  const bool units_only = field_positions.empty();
  if (!units_only && field_positions.size() != field.vertex_count())
    return InvalidArgument(at + std::to_string(field_positions.size()) + " positions for " +
                           std::to_string(field.vertex_count()) + " vertices");
  const uint64_t units = field.unit_count();
  // Sizes first: the per-unit bound is the codec's (256 + 10 * 256 + 16384 * C bytes).
  uint64_t unit_bytes_total = 0;
  std::vector<UnitView> views(static_cast<size_t>(units));
  for (uint64_t u = 0; u < units; ++u) {
    SLF_ASSIGN_OR_RETURN(views[size_t(u)], slf::advanced::unit_view(field, u));  // checked by the reader
    const UnitView& v = views[size_t(u)];
    unit_bytes_total += 256 + 10ull * v.nonnull_subblocks + uint64_t(v.coefficient_count) * (v.table ? 1 : v.channels);
  }
  const uint64_t table_bytes_total = d.vq ? field.group_count() * 256ull * uint64_t(d.channels) : 0;
  const uint64_t total = unit_bytes_total + table_bytes_total + field_positions.size() * 24ull +
                         (units_only ? 0 : field.vertex_count() * 8ull);
  if (total > kMaxGpuFieldBytes || unit_bytes_total > uint64_t(UINT32_MAX) - 4)
    return LimitExceeded(at + std::to_string(total) + " bytes to upload, over the limit of " +
                         std::to_string(kMaxGpuFieldBytes));

  std::vector<uint8_t> unit_bytes;
  unit_bytes.reserve(size_t(unit_bytes_total) + 4);
  std::vector<uint32_t> records(size_t(units) * 4);
  std::vector<uint8_t> tables(static_cast<size_t>(table_bytes_total));
  for (uint64_t u = 0; u < units; ++u) {
    const UnitView& v = views[size_t(u)];
    const size_t ns = v.nonnull_subblocks;
    const size_t stream = size_t(v.coefficient_count) * size_t(v.table ? 1 : v.channels);
    records[size_t(u) * 4 + 0] = uint32_t(unit_bytes.size());
    records[size_t(u) * 4 + 1] = uint32_t(ns);
    records[size_t(u) * 4 + 2] = v.coefficient_count;
    append_bytes(unit_bytes, v.tags, 256);
    append_bytes(unit_bytes, v.flags, 8 * ns);
    append_bytes(unit_bytes, v.offsets, 2 * ns);
    append_bytes(unit_bytes, v.stream, stream);
    if (v.table) {
      const uint64_t group = u / uint64_t(d.group_size);
      const size_t table_at = size_t(group) * 256 * size_t(d.channels);
      records[size_t(u) * 4 + 3] = uint32_t(table_at);
      std::memcpy(&tables[table_at], v.table, size_t(v.table_entries) * size_t(d.channels));
    }
  }
  pad4(unit_bytes);
  pad4(tables);
  if (tables.empty()) tables.resize(4, 0);
  std::vector<double> positions;
  positions.reserve(field_positions.size() * 3);
  for (const glm::dvec3& p : field_positions) positions.insert(positions.end(), {p.x, p.y, p.z});
  if (units_only) positions.assign(1, 0.0);  // GL buffers are not empty

  SLF_RETURN_IF_ERROR(backend.make_current());
  std::unique_ptr<GpuFieldDecoder> g(new GpuFieldDecoder());
  g->backend_ = &backend;
  g->vertex_count_ = int64_t(field.vertex_count());
  g->units_only_ = units_only;
  g->channels_ = d.channels;
  g->level_ = d.directional_level;
  g->vq_ = d.vq ? 1 : 0;
  g->alpha_mode_ = int(d.alpha_mode);

  // Compile before allocating: a context without compute shaders or doubles says so here.
  SLF_ASSIGN_OR_RETURN(g->program_, compile_decoding_program(gpu_shader::kDecodeMain, at));
  GLint64 max_block = 0;
  glGetInteger64v(GL_MAX_SHADER_STORAGE_BLOCK_SIZE, &max_block);
  if (uint64_t(max_block) < unit_bytes.size() || uint64_t(max_block) < positions.size() * 8)
    return LimitExceeded(at + std::to_string(unit_bytes.size()) + " bytes of units exceed this GL's largest storage block (" +
                         std::to_string(max_block) + ")");

  glGenBuffers(7, g->buffers_);
  auto upload = [&](int index, const void* data, size_t n, GLenum usage) {
    glBindBuffer(GL_SHADER_STORAGE_BUFFER, g->buffers_[index]);
    glBufferData(GL_SHADER_STORAGE_BUFFER, GLsizeiptr(n), data, usage);
  };
  upload(0, unit_bytes.data(), unit_bytes.size(), GL_STATIC_DRAW);
  upload(1, records.data(), records.size() * 4, GL_STATIC_DRAW);
  upload(2, tables.data(), tables.size(), GL_STATIC_DRAW);
  upload(3, positions.data(), positions.size() * 8, GL_STATIC_DRAW);
  upload(4, nullptr, 4, GL_DYNAMIC_DRAW);
  const std::vector<uint32_t> zero(units_only ? 1 : size_t(field.vertex_count()), 0u);
  upload(5, zero.data(), zero.size() * 4, GL_DYNAMIC_COPY);
  upload(6, nullptr, 6 * sizeof(double), GL_DYNAMIC_DRAW);
  glBindBuffer(GL_SHADER_STORAGE_BUFFER, 0);
  g->uploaded_bytes_ = unit_bytes.size() + records.size() * 4 + tables.size() + positions.size() * 8 + zero.size() * 4;
  SLF_RETURN_IF_ERROR(gl_status("uploading the field"));
  return g;
}

GpuFieldDecoder::~GpuFieldDecoder() {
  if (backend_ && backend_->make_current().ok()) {
    glDeleteBuffers(7, buffers_);
    if (program_) glDeleteProgram(program_);
  }
}

Status GpuFieldDecoder::decode(std::span<const uint32_t> vertices, bool parallel, const glm::dvec3& eye,
                               const glm::dvec3& forward, ColourFilter filter) {
  if (units_only_) return InvalidArgument("GPU decoding: the decoder was created without positions (units only)");
  if (vertices.empty()) return Status::Ok();
  for (uint32_t v : vertices)
    if (int64_t(v) >= vertex_count_)
      return InvalidArgument("GPU decoding: vertex " + std::to_string(v) + " >= " + std::to_string(vertex_count_));
  if (vertices.size() > size_t(INT32_MAX) / 64) return LimitExceeded("GPU decoding: too many vertices in one frame");
  SLF_RETURN_IF_ERROR(backend_->make_current());
  glBindBuffer(GL_SHADER_STORAGE_BUFFER, buffers_[4]);
  if (vertices.size() > list_capacity_) {
    glBufferData(GL_SHADER_STORAGE_BUFFER, GLsizeiptr(vertices.size() * 4), vertices.data(), GL_DYNAMIC_DRAW);
    list_capacity_ = vertices.size();
  } else {
    glBufferSubData(GL_SHADER_STORAGE_BUFFER, 0, GLsizeiptr(vertices.size() * 4), vertices.data());
  }
  const double frame[6] = {eye.x, eye.y, eye.z, forward.x, forward.y, forward.z};
  glBindBuffer(GL_SHADER_STORAGE_BUFFER, buffers_[6]);
  glBufferSubData(GL_SHADER_STORAGE_BUFFER, 0, sizeof frame, frame);
  glBindBuffer(GL_SHADER_STORAGE_BUFFER, 0);
  for (int b = 0; b < 7; ++b) glBindBufferBase(GL_SHADER_STORAGE_BUFFER, GLuint(b), buffers_[b]);
  use_with_field(program_);
  auto loc = [&](const char* name) { return glGetUniformLocation(program_, name); };
  glUniform1i(loc("u_parallel"), parallel ? 1 : 0);
  glUniform1i(loc("u_linear"), filter == ColourFilter::kInterpolated ? 1 : 0);
  glUniform1ui(loc("u_count"), GLuint(vertices.size()));
  glDispatchCompute(GLuint((vertices.size() + 63) / 64), 1, 1);
  // The draw reads the colours as a vertex attribute.
  glMemoryBarrier(GL_VERTEX_ATTRIB_ARRAY_BARRIER_BIT | GL_BUFFER_UPDATE_BARRIER_BIT);
  glUseProgram(0);
  for (int b = 0; b < 7; ++b) glBindBufferBase(GL_SHADER_STORAGE_BUFFER, GLuint(b), 0);
  return gl_status("decode dispatch");
}

void GpuFieldDecoder::use_with_field(uint32_t program) const {
  for (int b = 0; b < 3; ++b) glBindBufferBase(GL_SHADER_STORAGE_BUFFER, GLuint(b), buffers_[b]);
  glUseProgram(program);
  auto loc = [&](const char* name) { return glGetUniformLocation(program, name); };
  glUniform1i(loc("u_level"), level_);
  glUniform1i(loc("u_coarsening"), coarsening_);
  glUniform1i(loc("u_channels"), channels_);
  glUniform1i(loc("u_vq"), vq_);
  glUniform1i(loc("u_alpha_mode"), alpha_mode_);
}

Status GpuFieldDecoder::set_level_of_detail(int coarsening) {
  const int most = std::min(kMaxLodCoarsening, level_);
  if (coarsening < 0 || coarsening > most)
    return InvalidArgument("GPU decoding: level of detail " + std::to_string(coarsening) + " outside 0.." +
                           std::to_string(most));
  coarsening_ = coarsening;
  return Status::Ok();
}

StatusOr<std::vector<uint8_t>> GpuFieldDecoder::read_colours() const {
  if (units_only_) return InvalidArgument("GPU decoding: the decoder was created without positions (units only)");
  SLF_RETURN_IF_ERROR(backend_->make_current());
  std::vector<uint8_t> out(size_t(vertex_count_) * 4);
  glBindBuffer(GL_SHADER_STORAGE_BUFFER, buffers_[5]);
  glGetBufferSubData(GL_SHADER_STORAGE_BUFFER, 0, GLsizeiptr(out.size()), out.data());
  glBindBuffer(GL_SHADER_STORAGE_BUFFER, 0);
  SLF_RETURN_IF_ERROR(gl_status("reading the colours back"));
  return out;
}

}  // namespace slf
