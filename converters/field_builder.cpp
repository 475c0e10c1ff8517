#include "converters/field_builder.h"

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <cmath>
#include <cstring>
#include <memory>
#include <mutex>

#include <glm/geometric.hpp>

#include "format/codec/unit_codec.h"
#include "format/codec/unit_layout.h"
#include "format/container/field_writer.h"
#include "format/container/shard.h"
#include "format/core/crc32c.h"
#include "format/core/parallel.h"
#include "format/image/image.h"

namespace slf {
namespace {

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

// The part of the plan a shard carries, for merge to rebuild it.
shard::Header shard_header(const Plan& plan, const BuildReport& report, int shard_index, int shard_count) {
  shard::Header h;
  h.description = plan.desc;
  h.tau = plan.tau;
  h.alpha = plan.alpha;
  h.source_fingerprint = plan.source_fingerprint;
  h.writer = plan.writer;
  h.shard_index = uint32_t(shard_index);
  h.shard_count = uint32_t(shard_count);
  h.group_count = plan.groups;
  h.first_group = report.first_group;
  h.end_group = report.end_group;
  h.metadata = plan.metadata;
  return h;
}

shard::Coverage shard_coverage(const BuildReport& r) {
  return {r.rays, r.covered, r.part_names, r.part_covered};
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
      SLF_ASSIGN_OR_RETURN(ProxyMesh proxy, container::decode_proxy_chunk(plan.proxy_chunk, Limits{}));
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

class ShardSink final : public GroupSink {
 public:
  static StatusOr<std::unique_ptr<ShardSink>> Create(const std::string& path, const shard::Header& header,
                                                     const std::vector<uint8_t>& proxy_chunk) {
    std::unique_ptr<ShardSink> s(new ShardSink());
    SLF_ASSIGN_OR_RETURN(s->writer_, shard::Writer::Create(path, header, proxy_chunk));
    return s;
  }
  Status add(const EncodedGroup& g) override { return writer_->add_group(g); }
  Status finish(const BuildReport& report) override { return writer_->finish(shard_coverage(report)); }

 private:
  ShardSink() = default;
  std::unique_ptr<shard::Writer> writer_;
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
  report.first_group = shard::first_group_of(plan.groups, uint32_t(o.shard_index), uint32_t(o.shard_count));
  report.end_group = shard::first_group_of(plan.groups, uint32_t(o.shard_index + 1), uint32_t(o.shard_count));
  report.part_names = source.part_names();
  report.part_covered.assign(report.part_names.size(), 0);
  report.centre = centre;
  report.radius = radius;

  std::unique_ptr<GroupSink> sink;
  if (o.shard_count > 1) {
    SLF_ASSIGN_OR_RETURN(sink, ShardSink::Create(out_path, shard_header(plan, report, o.shard_index, o.shard_count),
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

  const std::unique_ptr<const DirectionSet> direction_set = source.prepare_directions(directions);
  auto build_group = [&](uint64_t g, Slot& slot) {
    slot.rays = slot.covered = 0;
    slot.part_covered.assign(parts, 0);
    std::vector<RaySample> samples(directions.size());
    std::vector<uint8_t> sphere(directions.size() * channels);
    int64_t cached_vertex = -1;
    int64_t current_unit = 0;
    auto render = [&](int64_t v) -> const uint8_t* {
      if (v == cached_vertex) return sphere.data();
      cached_vertex = v;
      glm::dvec3 p = centre + radius * mesh.vertices[size_t(v)];
      source.sample_directions(p, *direction_set, samples);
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

  // Groups are handed out in order and written in order as soon as each is the next one,
  // so a slow group holds back only the writing, never the other threads, while at most
  // `in_flight` groups are built and not yet written (group g uses slot g % in_flight,
  // free once group g - in_flight is written). Whichever thread completes the next group
  // writes it and those after it that are ready, under the lock.
  std::mutex mutex;
  std::condition_variable slot_freed;
  uint64_t next_group = report.first_group, next_write = report.first_group;
  std::vector<uint8_t> ready(slots.size(), 0);
  Status failure = Status::Ok();
  bool stop = false;
  auto write_ready = [&]() {  // with the lock held
    while (!stop && next_write < report.end_group && ready[size_t(next_write % uint64_t(in_flight))]) {
      const uint64_t g = next_write;
      Slot& slot = slots[size_t(g % uint64_t(in_flight))];
      ready[size_t(g % uint64_t(in_flight))] = 0;
      Status st = slot.group.ok() ? sink->add(*slot.group) : slot.group.status().with_context("group " + std::to_string(g));
      if (!st.ok()) {
        failure = st;
        stop = true;
        break;
      }
      progress.advance(slot.group->units.size());
      slot.group = Status(ErrorCode::kInternal, "consumed");
      report.rays += slot.rays;
      report.covered += slot.covered;
      for (size_t i = 0; i < parts; ++i) report.part_covered[i] += slot.part_covered[i];
      ++next_write;
    }
    slot_freed.notify_all();
  };
  auto worker = [&](int64_t) {
    for (;;) {
      uint64_t g;
      {
        std::unique_lock<std::mutex> lock(mutex);
        if (stop || next_group >= report.end_group) return;
        g = next_group++;
        slot_freed.wait(lock, [&] { return stop || g < next_write + uint64_t(in_flight); });
        if (stop) return;
      }
      try {
        build_group(g, slots[size_t(g % uint64_t(in_flight))]);
      } catch (...) {
        std::lock_guard<std::mutex> lock(mutex);
        stop = true;
        slot_freed.notify_all();
        throw;
      }
      std::lock_guard<std::mutex> lock(mutex);
      ready[size_t(g % uint64_t(in_flight))] = 1;
      write_ready();
    }
  };
  // One long-running worker per thread; parallel_for marks them as workers, so the
  // encoder's own parallel loops run serially inside them.
  parallel_for(0, threads, worker, threads);
  if (!failure.ok()) return failure;
  SLF_RETURN_IF_ERROR(sink->finish(report));
  progress.finish();
  report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return report;
}

StatusOr<BuildReport> merge_shards(const std::vector<std::string>& paths, const std::string& out_path) {
  auto start = std::chrono::steady_clock::now();
  if (paths.empty()) return InvalidArgument("merge: no shard files given");
  std::vector<shard::Reader> shards;
  for (const auto& p : paths) {
    SLF_ASSIGN_OR_RETURN(shard::Reader r, shard::Reader::Open(p));
    shards.push_back(std::move(r));
  }
  std::sort(shards.begin(), shards.end(), [](const shard::Reader& a, const shard::Reader& b) {
    return a.header().shard_index < b.header().shard_index;
  });
  const shard::Header& h = shards[0].header();
  const uint32_t n = h.shard_count;
  if (shards.size() != n)
    return InvalidArgument("merge: the shards are " + std::to_string(n) + " parts of a conversion, " +
                           std::to_string(shards.size()) + " were given");
  for (uint32_t i = 0; i < n; ++i) {
    const shard::Reader& s = shards[i];
    if (s.header().shard_index != i)
      return InvalidArgument("merge: shard " + std::to_string(i) + "/" + std::to_string(n) + " is missing");
    if (!shard::same_conversion(s.header_bytes(), shards[0].header_bytes()) || s.proxy_chunk() != shards[0].proxy_chunk())
      return InvalidArgument("merge: '" + s.path() + "' belongs to a different conversion");
  }
  Plan plan;
  plan.desc = h.description;
  plan.writer = h.writer;
  plan.metadata = h.metadata;
  plan.proxy_chunk = shards[0].take_proxy_chunk();
  if (!plan.proxy_chunk.empty()) {
    Status proxy = container::decode_proxy_chunk(plan.proxy_chunk, Limits{}).status();
    if (!proxy.ok()) return FormatError("'" + shards[0].path() + "': proxy record: " + proxy.message());
  }

  SLF_ASSIGN_OR_RETURN(auto sink, SlfSink::Create(out_path, plan));
  BuildReport report;
  report.vertex_count = h.description.vertex_count;
  report.group_count = h.group_count;
  report.end_group = report.group_count;
  report.centre = h.description.centre;
  report.radius = h.description.radius;
  for (auto& s : shards) {
    for (uint64_t g = s.header().first_group; g < s.header().end_group; ++g) {
      SLF_ASSIGN_OR_RETURN(EncodedGroup group, s.next_group(g));
      Status st = sink->add(group);
      if (!st.ok()) return st.with_context("'" + s.path() + "' group " + std::to_string(g));
      report.unit_count += group.units.size();
    }
    SLF_ASSIGN_OR_RETURN(shard::Coverage c, s.coverage());
    report.rays += c.rays;
    report.covered += c.covered;
    if (report.part_names.empty()) report.part_covered.assign(c.part_names.size(), 0);
    if (report.part_covered.size() != c.part_names.size())
      return FormatError("'" + s.path() + "': coverage parts differ");
    if (report.part_names.size() < c.part_names.size()) report.part_names = c.part_names;
    for (size_t i = 0; i < c.part_covered.size(); ++i) report.part_covered[i] += c.part_covered[i];
  }
  SLF_RETURN_IF_ERROR(sink->finish(report));
  report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return report;
}

}  // namespace slf
