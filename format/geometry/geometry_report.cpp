// `slf info --geometry`: the sphere tables, computed (not quoted) on every call.
#include "format/geometry/geometry_report.h"

#include <algorithm>
#include <cstdio>
#include <string>
#include <vector>

#include <glm/geometric.hpp>

#include "format/geometry/directional_sphere.h"
#include "format/geometry/positional_sphere.h"

namespace slf {
namespace {

struct DirectionalRow {
  int level, width, height;
  int64_t directions;
  double spread[2];  // max / min leaf solid angle: octahedral, equal-area
};

struct PositionalRow {
  const char* base;
  int level;
  int64_t vertices, triangles;
  double coherent_deg, random_deg, edge_deg;
};

double mean_edge_angle(const TriangleMesh& m) {
  double sum = 0;
  for (const auto& t : m.triangles) {
    const glm::dvec3& a = m.vertices[t[0]];
    const glm::dvec3& b = m.vertices[t[1]];
    sum += std::atan2(glm::length(glm::cross(a, b)), glm::dot(a, b));
  }
  return m.triangles.empty() ? 0 : sum / double(m.triangles.size());
}

constexpr int kReportPositionalLevels = 7;

double spread(const DirectionalSphere& s) {
  double lo = 1e300, hi = 0;
  for (int r = 0; r < s.height(); ++r)
    for (int c = 0; c < s.width(); ++c) {
      const double a = s.solid_angle({r, c});
      lo = std::min(lo, a);
      hi = std::max(hi, a);
    }
  return hi / lo;
}

std::string fmt(const char* f, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

}  // namespace

void write_geometry_report(std::ostream& out, bool json) {
  std::vector<DirectionalRow> dir;
  for (int level = 0; level <= kMaxDirectionalLevel; ++level) {
    DirectionalRow row{level, 0, 0, 0, {0, 0}};
    for (int m = 0; m < 2; ++m) {
      const auto s = DirectionalSphere::Create(level, DirectionalMap(m));
      row.width = s->width();
      row.height = s->height();
      row.directions = s->cell_count();
      row.spread[m] = spread(*s);
    }
    dir.push_back(row);
  }
  std::vector<PositionalRow> pos;
  constexpr double kDeg = 180.0 / 3.14159265358979323846;
  for (auto base : {PositionalBase::kOctahedron, PositionalBase::kIcosahedron,
                    PositionalBase::kBipyramid16}) {
    for (int level = 0; level <= kReportPositionalLevels; ++level) {
      const auto mesh = make_positional_sphere(base, level);
      if (!mesh.ok()) continue;
      pos.push_back({positional_base_name(base), level, int64_t(mesh->vertices.size()),
                     int64_t(mesh->triangles.size()),
                     mean_consecutive_angle(mesh->vertices) * kDeg,
                     mean_random_order_angle(mesh->vertices) * kDeg,
                     mean_edge_angle(*mesh) * kDeg});
    }
  }

  if (json) {
    out << "{\n  \"directional\": [\n";
    for (size_t i = 0; i < dir.size(); ++i) {
      const auto& r = dir[i];
      out << "    {\"level\": " << r.level << ", \"directions\": " << r.directions
          << ", \"width\": " << r.width << ", \"height\": " << r.height
          << ", \"solid_angle_max_over_min\": {\"octahedral\": " << fmt("%.6f", r.spread[0])
          << ", \"equal_area\": " << fmt("%.6f", r.spread[1]) << "}}"
          << (i + 1 < dir.size() ? ",\n" : "\n");
    }
    out << "  ],\n  \"positional\": [\n";
    for (size_t i = 0; i < pos.size(); ++i) {
      const auto& r = pos[i];
      out << "    {\"base\": \"" << r.base << "\", \"level\": " << r.level
          << ", \"vertices\": " << r.vertices << ", \"triangles\": " << r.triangles
          << ", \"mean_consecutive_angle_deg\": " << fmt("%.6f", r.coherent_deg)
          << ", \"mean_random_order_angle_deg\": " << fmt("%.6f", r.random_deg)
          << ", \"mean_edge_angle_deg\": " << fmt("%.6f", r.edge_deg) << "}"
          << (i + 1 < pos.size() ? ",\n" : "\n");
    }
    out << "  ]\n}\n";
    return;
  }

  out << "Directional sphere (8 octant quadtrees; array width 2^(L+2) x height 2^(L+1))\n"
      << "level  directions     array   max/min leaf solid angle\n"
      << "                                 octahedral  equal-area\n";
  for (const auto& r : dir) {
    char line[128];
    std::snprintf(line, sizeof line, "%5d  %10lld  %4d x %-4d %10.4f  %10.4f\n", r.level,
                  static_cast<long long>(r.directions), r.width, r.height, r.spread[0],
                  r.spread[1]);
    out << line;
  }
  out << "\nPositional sphere (base subdivided L times, projected; vertices in 3-D Hilbert order)\n"
      << "base         level    vertices   triangles   mean angle between consecutive vertices"
         "      mean edge\n"
      << "                                             stored order    random order   ratio\n";
  for (const auto& r : pos) {
    char line[160];
    std::snprintf(line, sizeof line,
                  "%-12s %5d  %10lld  %10lld  %10.4f deg  %10.4f deg  %6.3f  %10.4f deg\n",
                  r.base, r.level, static_cast<long long>(r.vertices),
                  static_cast<long long>(r.triangles), r.coherent_deg, r.random_deg,
                  r.random_deg > 0 ? r.coherent_deg / r.random_deg : 0.0, r.edge_deg);
    out << line;
  }
}

}  // namespace slf
