#include "converters/field_builder.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <memory>

#include <glm/geometric.hpp>

#include "format/codec/unit_codec.h"
#include "format/codec/unit_layout.h"
#include "format/container/field_writer.h"
#include "format/core/bytes.h"
#include "format/core/checked.h"
#include "format/core/crc32c.h"
#include "format/core/file_io.h"
#include "format/core/parallel.h"
#include "format/image/image.h"

namespace slf {
namespace {

// 3: the writer options carry unit_frame_units (framed unit data).
constexpr char kShardMagic[8] = {'S', 'L', 'F', 'S', 'H', 'R', 'D', '3'};
constexpr uint64_t kMaxShardRecord = uint64_t(64) << 20;
constexpr uint64_t kMaxShardProxyRecord = uint64_t(1) << 30;  // a large given proxy mesh

struct Plan {
  FieldDescription desc;
  // Encoder settings and the source's part names: shards that differ in them do not join
  // into a one-pass file.
  std::optional<double> tau;
  double alpha = 0;
  uint32_t source_fingerprint = 0;
  WriterOptions writer;
  std::vector<std::pair<std::string, std::string>> metadata;
  uint64_t units = 0, groups = 0;
  int group_size = 8;
  // The prxy chunk's content, or empty: every shard carries it, and merge checks they agree.
  std::vector<uint8_t> proxy_chunk;
};

// ---- shard records --------------------------------------------------------------------------

void put_string(ByteWriter& w, const std::string& s) {
  w.u32(uint32_t(s.size()));
  w.append(s.data(), s.size());
}

void put_compression(ByteWriter& w, const ChunkCompression& c) {
  w.u8(c.zstd ? 1 : 0);
  w.u32(uint32_t(int32_t(c.level)));
}

// The caller-settable part of the description (the stated figures are the writer's).
void put_description(ByteWriter& w, const FieldDescription& d) {
  for (uint8_t b : {uint8_t(d.positional_kind), uint8_t(d.positional_base), uint8_t(d.positional_level),
                    uint8_t(d.directional_level), uint8_t(d.directional_map), uint8_t(d.unit_placement),
                    uint8_t(d.group_size), uint8_t(d.vq), uint8_t(d.channels), uint8_t(d.colour_space),
                    uint8_t(d.alpha_mode)})
    w.u8(b);
  w.u64(d.vertex_count);
  for (int i = 0; i < 3; ++i) w.f64(d.centre[i]);
  w.f64(d.radius);
  for (double m : d.world_transform) w.f64(m);
}

FieldDescription get_description(ByteReader& r) {
  FieldDescription d;
  d.positional_kind = PositionalKind(r.u8());
  d.positional_base = PositionalBase(r.u8());
  d.positional_level = r.u8();
  d.directional_level = r.u8();
  d.directional_map = DirectionalMap(r.u8());
  d.unit_placement = r.u8();
  d.group_size = r.u8();
  d.vq = r.u8() != 0;
  d.channels = r.u8();
  d.colour_space = ColourSpace(r.u8());
  d.alpha_mode = AlphaMode(r.u8());
  d.vertex_count = r.u64();
  for (int i = 0; i < 3; ++i) d.centre[i] = r.f64();
  d.radius = r.f64();
  for (double& m : d.world_transform) m = r.f64();
  return d;
}

// Bytes of put_description, then of the writer options: the part shards must share.
constexpr size_t kPlanFixedBytes = 11 + 8 + 8 * 4 + 8 * 16 + 1 + 8 + 8 + 4 + 6 * 5 + 1 + 4;

std::vector<uint8_t> serialise_plan(const Plan& plan, int shard_index, int shard_count, uint64_t g0, uint64_t g1) {
  ByteWriter w;
  put_description(w, plan.desc);
  w.u8(plan.tau ? 1 : 0);
  w.f64(plan.tau.value_or(0.0));
  w.f64(plan.alpha);
  w.u32(plan.source_fingerprint);
  for (const auto* c : {&plan.writer.units, &plan.writer.index, &plan.writer.tables, &plan.writer.mesh,
                        &plan.writer.metadata, &plan.writer.proxy})
    put_compression(w, *c);
  // Bit 7: the generated mesh is left out (WriterOptions::store_generated_mesh false).
  w.u8(uint8_t(uint8_t(plan.writer.mesh_encoding) | (plan.writer.store_generated_mesh ? 0 : 0x80)));
  w.u32(plan.writer.unit_frame_units);
  w.u32(uint32_t(shard_index));
  w.u32(uint32_t(shard_count));
  w.u64(plan.groups);
  w.u64(g0);
  w.u64(g1);
  w.u32(uint32_t(plan.metadata.size()));
  for (const auto& [k, v] : plan.metadata) {
    put_string(w, k);
    put_string(w, v);
  }
  return std::move(w.bytes());
}

std::vector<uint8_t> serialise_group(const EncodedGroup& g) {
  ByteWriter w;
  w.u32(uint32_t(g.units.size()));
  w.u8(g.table ? 1 : 0);
  if (g.table) {
    w.u16(uint16_t(g.table->entries));
    w.u8(uint8_t(g.table->channels));
    w.u32(uint32_t(g.table->data.size()));
    w.append(g.table->data.data(), g.table->data.size());
  }
  for (const auto& u : g.units) {
    w.u16(u.nonnull_subblocks);
    w.u32(u.coefficient_count);
    w.append(u.tags.data(), u.tags.size());
    w.u32(uint32_t(u.flags.size()));
    w.append(u.flags.data(), u.flags.size());
    w.u32(uint32_t(u.offsets.size()));
    for (uint16_t o : u.offsets) w.u16(o);
    w.u32(uint32_t(u.stream.size()));
    w.append(u.stream.data(), u.stream.size());
  }
  return std::move(w.bytes());
}

// A record: u64 length, u32 CRC-32C of the payload, payload.
Status write_record(AtomicFile& f, const std::vector<uint8_t>& payload) {
  uint8_t head[12];
  store_u64le(head, payload.size());
  store_u32le(head + 8, crc32c(payload.data(), payload.size()));
  SLF_RETURN_IF_ERROR(f.write(head, sizeof head));
  return f.write(payload.data(), payload.size());
}

class ShardReader {
 public:
  static StatusOr<ShardReader> Open(const std::string& path) {
    ShardReader r;
    r.path_ = path;
    SLF_ASSIGN_OR_RETURN(r.file_, RandomAccessFile::Open(path, RandomAccessFile::Mode::kPread));
    uint8_t magic[8];
    Status st = r.file_->read(0, 8, magic);
    if (!st.ok() || std::memcmp(magic, kShardMagic, 8) != 0)
      return FormatError("'" + path + "': not an slf shard file (bad signature at offset 0)");
    r.pos_ = 8;
    return r;
  }
  StatusOr<std::vector<uint8_t>> record(const char* what, uint64_t max_bytes = kMaxShardRecord) {
    uint8_t head[12];
    if (!file_->read(pos_, 12, head).ok())
      return Truncated("'" + path_ + "': " + what + " record at offset " + std::to_string(pos_) + " is truncated");
    uint64_t n = load_u64le(head);
    if (n > max_bytes || !range_within(pos_ + 12, n, file_->size()))
      return FormatError("'" + path_ + "': " + what + " record at offset " + std::to_string(pos_) +
                         " has an impossible length " + std::to_string(n));
    std::vector<uint8_t> payload(n);
    SLF_RETURN_IF_ERROR(file_->read(pos_ + 12, n, payload.data()));
    if (crc32c(payload.data(), n) != load_u32le(head + 8))
      return ChecksumMismatch("'" + path_ + "': " + what + " record at offset " + std::to_string(pos_) +
                              ": CRC-32C mismatch");
    pos_ += 12 + n;
    return payload;
  }
  bool at_end() const { return pos_ == file_->size(); }
  const std::string& path() const { return path_; }

 private:
  ShardReader() = default;
  std::string path_;
  std::shared_ptr<RandomAccessFile> file_;
  uint64_t pos_ = 0;
};

StatusOr<EncodedGroup> parse_group(const std::vector<uint8_t>& bytes, const std::string& where) {
  ByteReader r(bytes.data(), bytes.size());
  auto bad = [&](const std::string& m) { return FormatError(where + ": " + m); };
  EncodedGroup g;
  uint32_t n = r.u32();
  if (!r.ok() || n < 1 || n > 8) return bad("group has " + std::to_string(n) + " units (1..8)");
  uint8_t has_table = r.u8();
  if (has_table > 1) return bad("bad colour-table flag");
  if (has_table) {
    ColourTable t;
    t.entries = r.u16();
    t.channels = r.u8();
    uint32_t len = r.u32();
    if (!r.ok() || (t.channels != 3 && t.channels != 4) || t.entries < 1 || t.entries > kColourTableEntries ||
        len != uint32_t(t.entries * t.channels) || len > r.remaining())
      return bad("malformed colour table");
    const uint8_t* p = r.bytes(len);
    t.data.assign(p, p + len);
    g.table = std::move(t);
  }
  for (uint32_t i = 0; i < n; ++i) {
    EncodedUnit u;
    u.nonnull_subblocks = r.u16();
    u.coefficient_count = r.u32();
    const uint8_t* tags = r.bytes(kSubblockCount);
    uint32_t nf = r.u32();
    if (!r.ok() || !tags || nf > 8 * kSubblockCount || nf > r.remaining()) return bad("malformed unit " + std::to_string(i));
    std::memcpy(u.tags.data(), tags, kSubblockCount);
    const uint8_t* flags = r.bytes(nf);
    u.flags.assign(flags, flags + nf);
    uint32_t no = r.u32();
    if (!r.ok() || no > kSubblockCount || uint64_t(no) * 2 > r.remaining()) return bad("malformed unit " + std::to_string(i));
    u.offsets.resize(no);
    for (auto& o : u.offsets) o = r.u16();
    uint32_t ns = r.u32();
    if (!r.ok() || ns > uint32_t(kUnitPixels) * 4 || ns > r.remaining()) return bad("malformed unit " + std::to_string(i));
    const uint8_t* stream = r.bytes(ns);
    u.stream.assign(stream, stream + ns);
    g.units.push_back(std::move(u));
  }
  if (!r.ok() || r.remaining() != 0) return bad("group record has trailing or missing bytes");
  return g;
}

// ---- planning -------------------------------------------------------------------------------

StatusOr<Plan> make_plan(const BuildOptions& o, const glm::dvec3& centre, double radius) {
  Plan plan;
  FieldDescription& d = plan.desc;
  d.positional_kind = PositionalKind::kGenerated;
  d.positional_base = o.positional_base;
  d.positional_level = o.positional_level;
  if (o.positional_level < 0 || o.positional_level > kMaxPositionalLevel)
    return InvalidArgument("positional level must be in 0.." + std::to_string(kMaxPositionalLevel));
  if (o.directional_level < 0 || o.directional_level > kMaxDirectionalLevel)
    return InvalidArgument("directional level must be in 0.." + std::to_string(kMaxDirectionalLevel));
  int64_t vertices = positional_vertex_count(o.positional_base, o.positional_level);
  if (vertices <= 0) return InvalidArgument("unknown positional base");
  d.vertex_count = uint64_t(vertices);
  d.directional_level = o.directional_level;
  d.directional_map = o.directional_map;
  SLF_ASSIGN_OR_RETURN(UnitLayout layout, UnitLayout::Create(o.directional_level, vertices));
  plan.group_size = o.group_size == 0 ? layout.default_group_size() : o.group_size;
  if (plan.group_size < 1 || plan.group_size > 8) return InvalidArgument("group size must be in 1..8");
  d.group_size = plan.group_size;
  d.vq = o.vq;
  d.channels = o.rgba ? 4 : 3;
  d.alpha_mode = o.rgba ? AlphaMode::kStraight : AlphaMode::kNone;
  d.colour_space = o.colour_space;
  d.centre = centre;
  d.radius = radius;
  SLF_RETURN_IF_ERROR(validate_description(d));
  if (o.tau && !(std::isfinite(*o.tau) && *o.tau >= 0)) return InvalidArgument("tau must be finite and >= 0");
  if (!o.tau && !(o.alpha > 0 && o.alpha <= 1)) return InvalidArgument("alpha must be in (0, 1]");
  for (float b : o.background)
    if (!std::isfinite(b)) return InvalidArgument("background must be finite");
  if (o.zstd) plan.writer = WriterOptions::all_zstd(o.zstd_level);
  if (o.unit_frame_groups < 0 || o.unit_frame_groups > 1 << 20)
    return InvalidArgument("unit frames must be 0..2^20 groups, got " + std::to_string(o.unit_frame_groups));
  plan.writer.mesh_encoding = o.mesh_encoding;
  plan.writer.store_generated_mesh = o.store_generated_mesh;
  if (o.proxy) {
    auto chunk = container::encode_proxy_chunk(*o.proxy, o.proxy_origin, plan.writer.mesh_encoding);
    if (!chunk.ok()) return chunk.status().with_context("depth proxy");
    plan.proxy_chunk = std::move(*chunk);
  }
  plan.metadata = o.metadata;
  plan.tau = o.tau;
  plan.alpha = o.alpha;
  plan.units = uint64_t(layout.unit_count());
  plan.groups = (plan.units + plan.group_size - 1) / plan.group_size;
  plan.writer.unit_frame_units =
      uint32_t(std::min<uint64_t>(uint64_t(o.unit_frame_groups) * uint64_t(plan.group_size), plan.units));
  if (o.shard_count < 1 || o.shard_index < 0 || o.shard_index >= o.shard_count)
    return InvalidArgument("shard must be k/N with 0 <= k < N (got " + std::to_string(o.shard_index) + "/" +
                           std::to_string(o.shard_count) + ")");
  if (uint64_t(o.shard_count) > plan.groups)
    return InvalidArgument("more shards (" + std::to_string(o.shard_count) + ") than groups (" +
                           std::to_string(plan.groups) + ")");
  return plan;
}

// The sink the groups go to: the .slf writer, or a shard file.
class GroupSink {
 public:
  virtual ~GroupSink() = default;
  virtual Status add(const EncodedGroup& g) = 0;
  virtual Status finish(const BuildReport& report) = 0;
};

class SlfSink final : public GroupSink {
 public:
  static StatusOr<std::unique_ptr<SlfSink>> Create(const std::string& path, const Plan& plan) {
    std::unique_ptr<SlfSink> s(new SlfSink());
    SLF_ASSIGN_OR_RETURN(s->writer_, FieldWriter::Create(path, plan.desc, plan.writer));
    for (const auto& [k, v] : plan.metadata) SLF_RETURN_IF_ERROR(s->writer_->set_metadata(k, v));
    if (!plan.proxy_chunk.empty()) {
      SLF_ASSIGN_OR_RETURN(ProxyMesh proxy, container::decode_proxy_chunk(plan.proxy_chunk, MeshChunkLimits{}));
      SLF_RETURN_IF_ERROR(s->writer_->set_proxy(std::move(proxy.mesh), proxy.origin));
    }
    return s;
  }
  Status add(const EncodedGroup& g) override { return writer_->add_group(g); }
  Status finish(const BuildReport&) override { return writer_->finish(); }

 private:
  SlfSink() = default;
  std::unique_ptr<FieldWriter> writer_;
};

std::vector<uint8_t> serialise_coverage(const BuildReport& r) {
  ByteWriter w;
  w.u64(r.rays);
  w.u64(r.covered);
  w.u32(uint32_t(r.part_names.size()));
  for (size_t i = 0; i < r.part_names.size(); ++i) {
    put_string(w, r.part_names[i]);
    w.u64(r.part_covered[i]);
  }
  return std::move(w.bytes());
}

class ShardSink final : public GroupSink {
 public:
  static StatusOr<std::unique_ptr<ShardSink>> Create(const std::string& path, const std::vector<uint8_t>& header,
                                                     const std::vector<uint8_t>& proxy_chunk) {
    std::unique_ptr<ShardSink> s(new ShardSink());
    SLF_ASSIGN_OR_RETURN(s->file_, AtomicFile::Create(path));
    SLF_RETURN_IF_ERROR(s->file_->write(kShardMagic, 8));
    SLF_RETURN_IF_ERROR(write_record(*s->file_, header));
    SLF_RETURN_IF_ERROR(write_record(*s->file_, proxy_chunk));
    return s;
  }
  Status add(const EncodedGroup& g) override { return write_record(*file_, serialise_group(g)); }
  Status finish(const BuildReport& report) override {
    SLF_RETURN_IF_ERROR(write_record(*file_, serialise_coverage(report)));
    return file_->commit();
  }

 private:
  ShardSink() = default;
  std::unique_ptr<AtomicFile> file_;
};

}  // namespace

Status derive_sphere(const RadianceSource& source, const BuildOptions& o, glm::dvec3* centre, double* radius) {
  glm::dvec3 lo(0.0), hi(0.0);
  bool have_bounds = (!o.centre || !o.radius) && source.bounds(lo, hi);
  if ((!o.centre || !o.radius) && !have_bounds)
    return InvalidArgument("the source has no bounds: give the positional sphere's centre and radius");
  *centre = o.centre ? *o.centre : (lo + hi) * 0.5;
  if (o.radius) {
    *radius = *o.radius;
  } else {
    // The farthest box corner from the centre (the half-diagonal when the centre is the
    // box's own), so the sphere holds the whole box.
    double r = 0;
    for (int i = 0; i < 8; ++i) {
      glm::dvec3 c((i & 1) ? hi.x : lo.x, (i & 2) ? hi.y : lo.y, (i & 4) ? hi.z : lo.z);
      r = std::max(r, glm::length(c - *centre));
    }
    *radius = r * o.radius_scale;
  }
  if (!std::isfinite(centre->x) || !std::isfinite(centre->y) || !std::isfinite(centre->z))
    return InvalidArgument("positional sphere centre must be finite");
  if (!std::isfinite(*radius) || !(*radius > 0))
    return InvalidArgument("positional sphere radius must be finite and > 0 (got " + std::to_string(*radius) + ")");
  return Status::Ok();
}

StatusOr<BuildReport> build_field(const RadianceSource& source, const BuildOptions& o, const std::string& out_path) {
  auto start = std::chrono::steady_clock::now();
  glm::dvec3 centre;
  double radius;
  SLF_RETURN_IF_ERROR(derive_sphere(source, o, &centre, &radius));
  SLF_ASSIGN_OR_RETURN(Plan plan, make_plan(o, centre, radius));
  for (const auto& name : source.part_names())
    plan.source_fingerprint = crc32c(name.data(), name.size(), crc32c("\n", 1, plan.source_fingerprint));
  SLF_ASSIGN_OR_RETURN(UnitLayout layout, UnitLayout::Create(o.directional_level, int64_t(plan.desc.vertex_count)));
  SLF_ASSIGN_OR_RETURN(DirectionalSphere dir, DirectionalSphere::Create(o.directional_level, o.directional_map));
  SLF_ASSIGN_OR_RETURN(TriangleMesh mesh, make_positional_sphere(o.positional_base, o.positional_level));

  const int W = dir.width(), H = dir.height();
  std::vector<glm::dvec3> directions(size_t(W) * H);
  for (int r = 0; r < H; ++r)
    for (int c = 0; c < W; ++c) directions[size_t(r) * W + c] = dir.centre(Cell{r, c});

  BuildReport report;
  report.vertex_count = plan.desc.vertex_count;
  report.unit_count = plan.units;
  report.group_count = plan.groups;
  report.first_group = plan.groups * uint64_t(o.shard_index) / uint64_t(o.shard_count);
  report.end_group = plan.groups * uint64_t(o.shard_index + 1) / uint64_t(o.shard_count);
  report.part_names = source.part_names();
  report.part_covered.assign(report.part_names.size(), 0);
  report.centre = centre;
  report.radius = radius;

  std::unique_ptr<GroupSink> sink;
  if (o.shard_count > 1) {
    SLF_ASSIGN_OR_RETURN(sink, ShardSink::Create(out_path,
                                                 serialise_plan(plan, o.shard_index, o.shard_count,
                                                                report.first_group, report.end_group),
                                                 plan.proxy_chunk));
  } else {
    SLF_ASSIGN_OR_RETURN(sink, SlfSink::Create(out_path, plan));
  }

  const int threads = resolve_thread_count(o.threads);
  const int in_flight = o.groups_in_flight > 0 ? o.groups_in_flight : 2 * threads;
  report.max_groups_in_flight = in_flight;
  const int channels = plan.desc.channels;
  EncodeOptions enc;
  enc.channels = channels;
  enc.tau = o.tau;
  enc.alpha = o.alpha;
  enc.vq = o.vq;
  const int ups = layout.units_per_sphere();
  const size_t parts = report.part_names.size();
  uint8_t background[4];
  for (int c = 0; c < 4; ++c) background[c] = to_u8(o.background[c]);

  struct Slot {
    StatusOr<EncodedGroup> group = Status(ErrorCode::kInternal, "not built");
    uint64_t rays = 0, covered = 0;
    std::vector<uint64_t> part_covered;
  };
  std::vector<Slot> slots(static_cast<size_t>(in_flight));
  uint64_t units_in_range = std::min(plan.units, report.end_group * plan.group_size) -
                            report.first_group * plan.group_size;
  Progress progress(o.shard_count > 1 ? "converting shard" : "converting", units_in_range, "units", o.progress);

  auto build_group = [&](uint64_t g, Slot& slot) {
    slot.rays = slot.covered = 0;
    slot.part_covered.assign(parts, 0);
    std::vector<Ray> rays(directions.size());
    std::vector<RaySample> samples(directions.size());
    std::vector<uint8_t> sphere(directions.size() * channels);
    int64_t cached_vertex = -1;
    int64_t current_unit = 0;
    auto render = [&](int64_t v) -> const uint8_t* {
      if (v == cached_vertex) return sphere.data();
      cached_vertex = v;
      glm::dvec3 p = centre + radius * mesh.vertices[size_t(v)];
      for (size_t i = 0; i < directions.size(); ++i) rays[i] = Ray{p, directions[i]};
      source.sample(rays, samples);
      bool count = ups == 1 || current_unit % ups == 0;
      for (size_t i = 0; i < samples.size(); ++i) {
        const RaySample& s = samples[i];
        uint8_t* px = &sphere[i * channels];
        if (s.covered) {
          px[0] = to_u8(s.r);
          px[1] = to_u8(s.g);
          px[2] = to_u8(s.b);
          if (channels == 4) px[3] = to_u8(s.a);
        } else {
          std::memcpy(px, background, size_t(channels));
        }
        if (count) {
          slot.rays++;
          if (s.covered) {
            slot.covered++;
            if (s.source >= 0 && size_t(s.source) < parts) slot.part_covered[size_t(s.source)]++;
          }
        }
      }
      return sphere.data();
    };
    uint64_t u0 = g * plan.group_size, u1 = std::min(plan.units, u0 + plan.group_size);
    std::vector<UnitImage> units;
    units.reserve(size_t(u1 - u0));
    for (uint64_t u = u0; u < u1; ++u) {
      current_unit = int64_t(u);
      auto unit = layout.gather_unit(int64_t(u), channels, render);
      if (!unit.ok()) {
        slot.group = unit.status();
        return;
      }
      units.push_back(std::move(*unit));
    }
    slot.group = encode_group(units, enc);
  };

  for (uint64_t b = report.first_group; b < report.end_group; b += uint64_t(in_flight)) {
    uint64_t e = std::min(report.end_group, b + uint64_t(in_flight));
    parallel_for(int64_t(b), int64_t(e), [&](int64_t g) {
      build_group(uint64_t(g), slots[size_t(uint64_t(g) - b)]);
    }, threads);
    for (uint64_t g = b; g < e; ++g) {
      Slot& slot = slots[size_t(g - b)];
      if (!slot.group.ok()) return slot.group.status().with_context("group " + std::to_string(g));
      SLF_RETURN_IF_ERROR(sink->add(*slot.group));
      progress.advance(slot.group->units.size());
      slot.group = Status(ErrorCode::kInternal, "consumed");
      report.rays += slot.rays;
      report.covered += slot.covered;
      for (size_t i = 0; i < parts; ++i) report.part_covered[i] += slot.part_covered[i];
    }
  }
  SLF_RETURN_IF_ERROR(sink->finish(report));
  progress.finish();
  report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return report;
}

StatusOr<BuildReport> merge_shards(const std::vector<std::string>& paths, const std::string& out_path) {
  auto start = std::chrono::steady_clock::now();
  if (paths.empty()) return InvalidArgument("merge: no shard files given");
  struct Shard {
    ShardReader reader;
    std::vector<uint8_t> header;
    std::vector<uint8_t> proxy;
    uint32_t index = 0, count = 0;
    uint64_t groups = 0, g0 = 0, g1 = 0;
  };
  std::vector<Shard> shards;
  for (const auto& p : paths) {
    SLF_ASSIGN_OR_RETURN(ShardReader r, ShardReader::Open(p));
    SLF_ASSIGN_OR_RETURN(std::vector<uint8_t> header, r.record("header"));
    // After the fixed part, 4 + 4 + 8 + 8 + 8 bytes name the shard; the rest (metadata)
    // must agree between shards.
    const size_t fixed = kPlanFixedBytes;
    if (header.size() < fixed + 32) return FormatError("'" + p + "': shard header is too short");
    SLF_ASSIGN_OR_RETURN(std::vector<uint8_t> proxy, r.record("proxy", kMaxShardProxyRecord));
    Shard s{std::move(r), {}, std::move(proxy), 0, 0, 0, 0, 0};
    const uint8_t* q = header.data() + fixed;
    s.index = load_u32le(q);
    s.count = load_u32le(q + 4);
    s.groups = load_u64le(q + 8);
    s.g0 = load_u64le(q + 16);
    s.g1 = load_u64le(q + 24);
    s.header = std::move(header);
    shards.push_back(std::move(s));
  }
  std::sort(shards.begin(), shards.end(), [](const Shard& a, const Shard& b) { return a.index < b.index; });
  const uint32_t n = shards[0].count;
  if (shards.size() != n)
    return InvalidArgument("merge: the shards are " + std::to_string(n) + " parts of a conversion, " +
                           std::to_string(shards.size()) + " were given");
  const size_t fixed = kPlanFixedBytes;
  for (uint32_t i = 0; i < n; ++i) {
    const Shard& s = shards[i];
    if (s.index != i) return InvalidArgument("merge: shard " + std::to_string(i) + "/" + std::to_string(n) + " is missing");
    bool same = s.count == n && s.groups == shards[0].groups &&
                std::equal(s.header.begin(), s.header.begin() + fixed, shards[0].header.begin()) &&
                s.header.size() == shards[0].header.size() &&
                std::equal(s.header.begin() + fixed + 32, s.header.end(), shards[0].header.begin() + fixed + 32) &&
                s.proxy == shards[0].proxy;
    if (!same) return InvalidArgument("merge: '" + s.reader.path() + "' belongs to a different conversion");
    uint64_t expect0 = s.groups * i / n, expect1 = s.groups * (i + 1) / n;
    if (s.g0 != expect0 || s.g1 != expect1)
      return FormatError("'" + s.reader.path() + "': group range does not match shard " + std::to_string(i) + "/" +
                         std::to_string(n));
  }
  const auto& h = shards[0].header;
  ByteReader r(h.data(), h.size());
  FieldDescription desc = get_description(r);
  if (!r.ok()) return FormatError("'" + shards[0].reader.path() + "': malformed shard header");
  Status valid = validate_description(desc);
  if (!valid.ok()) return FormatError("'" + shards[0].reader.path() + "': " + valid.message());
  Plan plan;
  plan.desc = desc;
  r.bytes(1 + 8 + 8 + 4);  // encoder settings and fingerprint: compared above, not needed
  for (auto* c : {&plan.writer.units, &plan.writer.index, &plan.writer.tables, &plan.writer.mesh,
                  &plan.writer.metadata, &plan.writer.proxy}) {
    c->zstd = r.u8() != 0;
    c->level = int32_t(r.u32());
  }
  const uint8_t mesh_byte = r.u8();
  const uint8_t mesh_encoding = mesh_byte & 0x7F;
  if (mesh_encoding > 1) return FormatError("'" + shards[0].reader.path() + "': bad mesh encoding");
  plan.writer.mesh_encoding = MeshEncoding(mesh_encoding);
  plan.writer.store_generated_mesh = (mesh_byte & 0x80) == 0;
  plan.writer.unit_frame_units = r.u32();
  r.bytes(32);
  uint32_t meta = r.u32();
  for (uint32_t i = 0; i < meta && r.ok(); ++i) {
    uint32_t kl = r.u32();
    const uint8_t* k = r.bytes(kl);
    uint32_t vl = r.u32();
    const uint8_t* v = r.bytes(vl);
    if (!k || !v) break;
    plan.metadata.emplace_back(std::string(reinterpret_cast<const char*>(k), kl),
                               std::string(reinterpret_cast<const char*>(v), vl));
  }
  if (!r.ok() || r.remaining() != 0) return FormatError("'" + shards[0].reader.path() + "': malformed shard header");
  plan.proxy_chunk = std::move(shards[0].proxy);
  if (!plan.proxy_chunk.empty()) {
    Status proxy = container::decode_proxy_chunk(plan.proxy_chunk, MeshChunkLimits{}).status();
    if (!proxy.ok()) return FormatError("'" + shards[0].reader.path() + "': proxy record: " + proxy.message());
  }

  SLF_ASSIGN_OR_RETURN(auto sink, SlfSink::Create(out_path, plan));
  BuildReport report;
  report.vertex_count = desc.vertex_count;
  report.group_count = shards[0].groups;
  report.end_group = report.group_count;
  report.centre = desc.centre;
  report.radius = desc.radius;
  for (auto& s : shards) {
    for (uint64_t g = s.g0; g < s.g1; ++g) {
      std::string where = "'" + s.reader.path() + "' group " + std::to_string(g);
      SLF_ASSIGN_OR_RETURN(std::vector<uint8_t> bytes, s.reader.record("group"));
      SLF_ASSIGN_OR_RETURN(EncodedGroup group, parse_group(bytes, where));
      Status st = sink->add(group);
      if (!st.ok()) return st.with_context(where);
      report.unit_count += group.units.size();
    }
    SLF_ASSIGN_OR_RETURN(std::vector<uint8_t> cov, s.reader.record("coverage"));
    ByteReader c(cov.data(), cov.size());
    report.rays += c.u64();
    report.covered += c.u64();
    uint32_t parts = c.u32();
    if (!c.ok() || parts > (1u << 16)) return FormatError("'" + s.reader.path() + "': malformed coverage record");
    if (report.part_names.empty()) report.part_covered.assign(parts, 0);
    if (report.part_covered.size() != parts) return FormatError("'" + s.reader.path() + "': coverage parts differ");
    bool names = report.part_names.size() < parts;
    for (uint32_t i = 0; i < parts; ++i) {
      uint32_t len = c.u32();
      const uint8_t* p = c.bytes(len);
      if (!p) return FormatError("'" + s.reader.path() + "': malformed coverage record");
      if (names) report.part_names.emplace_back(reinterpret_cast<const char*>(p), len);
      report.part_covered[i] += c.u64();
    }
    if (!c.ok() || c.remaining() != 0 || !s.reader.at_end())
      return FormatError("'" + s.reader.path() + "': trailing bytes after the coverage record");
  }
  SLF_RETURN_IF_ERROR(sink->finish(report));
  report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return report;
}

}  // namespace slf
