// slf info: what a file holds, or (--geometry) the tables of the two spheres.
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <array>
#include <cstdio>
#include <iostream>
#include <string>
#include <vector>

#include "cli/command.h"
#include "format/container/chunks.h"  // the feature bits
#include "format/geometry/geometry_report.h"
#include "format/geometry/positional_sphere.h"  // positional_base_name
#include "slf/field.h"

namespace slf::cli {
namespace {

const char* map_name(DirectionalMap m) { return m == DirectionalMap::kEqualArea ? "equal-area" : "octahedral"; }
const char* colour_space_name(ColourSpace c) { return c == ColourSpace::kLinear ? "linear" : "sRGB"; }
const char* alpha_mode_name(AlphaMode a) {
  switch (a) {
    case AlphaMode::kNone: return "none";
    case AlphaMode::kStraight: return "straight";
    case AlphaMode::kPremultiplied: return "premultiplied";
  }
  return "?";
}

const char* encoding_name(MeshEncoding e) { return e == MeshEncoding::kDraco ? "Draco" : "raw"; }

// The proxy's model-frame bounding box: lower corner, upper corner.
// The required-feature bits this version knows, by name (spec/slf.md section 2).
std::vector<std::string> required_feature_names(uint64_t bits) {
  std::vector<std::string> names;
  if (bits & container::kFeatureFramedUnits) names.push_back("framed unit data");
  if (bits & container::kFeatureGeneratedMeshOmitted) names.push_back("generated mesh omitted");
  return names;
}

bool mesh_omitted(const FileHeader& fi) { return fi.required_features & container::kFeatureGeneratedMeshOmitted; }

std::array<glm::dvec3, 2> bounds(const TriangleMesh& m) {
  std::array<glm::dvec3, 2> b{m.vertices.at(0), m.vertices.at(0)};
  for (const glm::dvec3& v : m.vertices)
    for (int k = 0; k < 3; ++k) {
      b[0][k] = std::min(b[0][k], v[k]);
      b[1][k] = std::max(b[1][k], v[k]);
    }
  return b;
}

struct Figures {
  uint64_t raw_bytes = 0;  // V * samples * channels: the uncompressed field
  double measured_ratio = 0;  // raw bytes over the file's size
};

Figures figures(const Field& f) {
  const FieldDescription& d = f.description();
  Figures x;
  x.raw_bytes = d.vertex_count * uint64_t(f.sphere_width()) * uint64_t(f.sphere_height()) * uint64_t(d.channels);
  x.measured_ratio = double(x.raw_bytes) / double(f.file_header().file_size);
  return x;
}

nlohmann::ordered_json to_json(const Field& f) {
  const FieldDescription& d = f.description();
  const FileHeader& fi = f.file_header();
  const Figures x = figures(f);
  nlohmann::ordered_json j;
  j["file"] = fi.path;
  j["header"] = {{"version", std::to_string(fi.version_major) + "." + std::to_string(fi.version_minor)},
                 {"required_features", fi.required_features},
                 {"required_feature_names", required_feature_names(fi.required_features)},
                 {"compatible_features", fi.compatible_features},
                 {"file_size", fi.file_size},
                 {"table_offset", fi.table_offset},
                 {"chunk_count", fi.chunks.size()}};
  j["chunks"] = nlohmann::ordered_json::array();
  for (const ChunkEntry& c : fi.chunks) {
    char crc[16];
    std::snprintf(crc, sizeof crc, "%08x", c.crc);
    j["chunks"].push_back({{"type", c.type},
                           {"critical", c.critical},
                           {"known", c.known},
                           {"coding", c.coding},
                           {"offset", c.offset},
                           {"stored_length", c.stored_length},
                           {"raw_length", c.raw_length},
                           {"crc32c", crc}});
  }
  nlohmann::ordered_json field;
  if (d.positional_kind == PositionalKind::kGenerated)
    field["positional"] = {{"kind", "generated"}, {"base", positional_base_name(d.positional_base)},
                           {"level", d.positional_level}, {"mesh_stored", !mesh_omitted(fi)}};
  else
    field["positional"] = {{"kind", "explicit mesh"}};
  field["vertices"] = d.vertex_count;
  field["directional"] = {{"level", d.directional_level},
                          {"map", map_name(d.directional_map)},
                          {"width", f.sphere_width()},
                          {"height", f.sphere_height()}};
  field["units"] = d.unit_count;
  field["unit_placement"] = d.unit_placement;
  field["group_size"] = d.group_size;
  field["groups"] = f.group_count();
  field["vq"] = d.vq;
  field["channels"] = d.channels == 4 ? "RGBA8" : "RGB8";
  field["colour_space"] = colour_space_name(d.colour_space);
  field["alpha_mode"] = alpha_mode_name(d.alpha_mode);
  field["centre"] = {d.centre.x, d.centre.y, d.centre.z};
  field["radius"] = d.radius;
  field["world_transform"] = d.world_transform;
  j["field"] = field;
  // A damaged proxy is described, not fatal: `slf validate` is the judge of the file.
  auto proxy = f.proxy();
  if (!proxy.ok()) {
    j["proxy"] = {{"error", proxy.status().to_string()}};
  } else if (!*proxy) {
    j["proxy"] = nullptr;
  } else {
    const ProxyMesh& p = **proxy;
    const auto box = bounds(p.mesh);
    j["proxy"] = {{"origin", proxy_origin_name(p.origin)},
                  {"vertices", p.mesh.vertices.size()},
                  {"triangles", p.mesh.triangles.size()},
                  {"encoding", encoding_name(p.encoding)},
                  {"bounds", {{box[0].x, box[0].y, box[0].z}, {box[1].x, box[1].y, box[1].z}}}};
  }
  j["figures"] = {{"alpha", d.stated_alpha},
                  {"beta", d.stated_beta},
                  {"coefficients", d.coefficient_total},
                  {"nonnull_subblocks", d.nonnull_total},
                  {"raw_bytes", x.raw_bytes},
                  {"stated_ratio", d.stated_ratio},
                  {"measured_ratio", x.measured_ratio}};
  nlohmann::ordered_json meta = nlohmann::ordered_json::object();
  for (const auto& [k, v] : f.metadata()) meta[k] = v;
  j["metadata"] = meta;
  return j;
}

void write_text(std::ostream& out, const Field& f) {
  const FieldDescription& d = f.description();
  const FileHeader& fi = f.file_header();
  const Figures x = figures(f);
  char line[256];
  out << fi.path << ": .slf " << fi.version_major << "." << fi.version_minor << ", " << fi.file_size
      << " bytes, " << fi.chunks.size() << " chunks (table at " << fi.table_offset << ")\n";
  if (fi.required_features || fi.compatible_features) {
    out << "  features: required " << fi.required_features;
    const auto names = required_feature_names(fi.required_features);
    for (size_t i = 0; i < names.size(); ++i) out << (i ? ", " : " (") << names[i] << (i + 1 == names.size() ? ")" : "");
    out << ", compatible " << fi.compatible_features << "\n";
  }
  out << "chunks:\n";
  for (const ChunkEntry& c : fi.chunks) {
    std::snprintf(line, sizeof line, "  %-4s %-9s %-4s offset %10llu  stored %10llu  raw %10llu  crc %08x%s\n",
                  c.type.c_str(), c.critical ? "critical" : "ancillary", c.coding.c_str(),
                  (unsigned long long)c.offset, (unsigned long long)c.stored_length,
                  (unsigned long long)c.raw_length, c.crc, c.known ? "" : "  (unknown, skipped)");
    out << line;
  }
  out << "field:\n";
  if (d.positional_kind == PositionalKind::kGenerated)
    out << "  positional sphere: " << positional_base_name(d.positional_base) << " level " << d.positional_level
        << ", " << d.vertex_count << " vertices"
        << (mesh_omitted(fi) ? ", mesh not stored (generated when read)" : "") << "\n";
  else
    out << "  positional sphere: explicit mesh, " << d.vertex_count << " vertices\n";
  out << "  directional spheres: level " << d.directional_level << " (" << f.sphere_width() << " x "
      << f.sphere_height() << "), " << map_name(d.directional_map) << " map\n";
  out << "  units: " << d.unit_count << " (placement " << d.unit_placement << "), groups of " << d.group_size
      << ": " << f.group_count() << ", VQ " << (d.vq ? "on" : "off") << "\n";
  out << "  colour: " << (d.channels == 4 ? "RGBA8" : "RGB8") << ", " << colour_space_name(d.colour_space)
      << ", alpha " << alpha_mode_name(d.alpha_mode) << "\n";
  std::snprintf(line, sizeof line, "  centre (%g, %g, %g), radius %g\n", d.centre.x, d.centre.y, d.centre.z, d.radius);
  out << line;
  bool identity = d.world_transform == kIdentityTransform;
  out << "  world transform:" << (identity ? " identity\n" : "\n");
  if (!identity) {
    for (int r = 0; r < 4; ++r) {
      std::snprintf(line, sizeof line, "    %12g %12g %12g %12g\n", d.world_transform[4 * r], d.world_transform[4 * r + 1],
                    d.world_transform[4 * r + 2], d.world_transform[4 * r + 3]);
      out << line;
    }
  }
  auto proxy = f.proxy();
  if (!proxy.ok()) {
    out << "proxy: unreadable: " << proxy.status().to_string() << "\n";
  } else if (!*proxy) {
    out << "proxy: none\n";
  } else {
    const ProxyMesh& p = **proxy;
    const auto box = bounds(p.mesh);
    out << "proxy: " << proxy_origin_name(p.origin) << ", " << p.mesh.vertices.size() << " vertices, "
        << p.mesh.triangles.size() << " triangles, " << encoding_name(p.encoding) << "\n";
    std::snprintf(line, sizeof line, "  model-frame bounds (%g, %g, %g) .. (%g, %g, %g)\n", box[0].x, box[0].y,
                  box[0].z, box[1].x, box[1].y, box[1].z);
    out << line;
  }
  std::snprintf(line, sizeof line,
                "figures:\n  alpha %.6f (%llu coefficients), beta %.6f (%llu non-null subblocks)\n"
                "  raw %llu bytes; ratio %.3f:1 stated (units + tables), %.3f:1 measured (whole file)\n",
                d.stated_alpha, (unsigned long long)d.coefficient_total, d.stated_beta,
                (unsigned long long)d.nonnull_total, (unsigned long long)x.raw_bytes, d.stated_ratio,
                x.measured_ratio);
  out << line;
  out << "metadata:" << (f.metadata().empty() ? " none\n" : "\n");
  for (const auto& [k, v] : f.metadata()) out << "  " << k << " = " << v << "\n";
}

std::function<int()> setup_info(CLI::App& sub) {
  struct Options {
    bool geometry = false;
    bool json = false;
    bool verify = false;
    std::string file;
  };
  auto opt = std::make_shared<Options>();
  sub.add_option("FILE", opt->file, "The .slf file to describe");
  sub.add_flag("--geometry", opt->geometry,
               "Print the directional-sphere table (levels 0-8) and positional-sphere counts");
  sub.add_flag("--json", opt->json, "Write JSON instead of text");
  sub.add_flag("--verify", opt->verify,
               "Also check every chunk's CRC, every unit's structure and the mesh (reads the whole file)");
  return [opt]() -> int {
    if (opt->geometry) {
      write_geometry_report(std::cout, opt->json);
      return kExitOk;
    }
    if (opt->file.empty()) {
      std::cerr << "slf info: give FILE or --geometry\n";
      return kExitUsage;
    }
    auto field = Field::Open(opt->file);
    if (!field.ok()) return report_error("info", field.status());
    if (opt->verify) {
      if (Status s = (*field)->verify_all(); !s.ok()) return report_error("info", s);
    }
    if (opt->json)
      std::cout << to_json(**field).dump(2) << "\n";
    else
      write_text(std::cout, **field);
    return kExitOk;
  };
}

}  // namespace
}  // namespace slf::cli

SLF_REGISTER_COMMAND(info, "info",
                     "Describe a .slf file (header, chunks, field, depth proxy, alpha, beta, ratios, metadata), or print "
                     "the sphere geometry tables",
                     slf::cli::setup_info)
