// The compute shader of viewer/gpu_depth_corrected.h: one invocation per pixel does what
// DepthCorrectedRenderer::render does for it (spec/viewer.md section 8): the pixel's ray in
// the model frame, its entry into the positional sphere, its first hit on the proxy (the
// reader's bounding-volume hierarchy, flattened), then the stored rays blended for it
// (kNearestRays: candidate cells from a per-cell table, nearest-vertex walks over the
// positional mesh, penalties, occlusion tests, ULR weights; kVertexDirections: the positional
// triangle from the reader's locator tables and each vertex's line through x), or the plain
// lookup; the colour composited over the background into a pixel buffer. Double precision
// throughout, as the CPU; the decoding (sample_cell, lookup_sample) is gpu_decode_shader.h's.
#pragma once

namespace slf::gpu_shader {

inline constexpr const char* kDepthCorrectMain = R"GLSL(
layout(local_size_x = 8, local_size_y = 8) in;

// Frame and field: see GpuDepthCorrectedRenderer::render for the layout.
layout(std430, binding = 3) readonly buffer Params { double params[]; };
layout(std430, binding = 4) readonly buffer UnitVertices { double unit_vertices[]; };  // 3 per vertex
// Per positional triangle 8 words: vertices, neighbours, orientation (0: clockwise), 0; then
// the locator grid's start triangles.
layout(std430, binding = 5) readonly buffer Locator { uint locator[]; };
layout(std430, binding = 6) readonly buffer Nodes { double nodes[]; };    // 8 per node
layout(std430, binding = 7) readonly buffer Leaves { double leaves[]; };  // 10 per entry
// Vertex v's neighbours are ring[ring[v] .. ring[v + 1]).
layout(std430, binding = 8) readonly buffer Ring { uint ring[]; };
// Per directional cell two (offset, count) pairs (selection radius, miss radius) into the
// entries that follow the 4 x u_sphere_cells header: cells packed row << 16 | col; entry k's
// sample direction is centres[3k ..].
layout(std430, binding = 9) readonly buffer Candidates { uint candidates[]; };
layout(std430, binding = 10) readonly buffer Centres { double centres[]; };
layout(std430, binding = 11) writeonly buffer Pixels { uint pixels[]; };
// sphere pixels, corrected, missed, all occluded, occluded vertices or rays
layout(std430, binding = 12) buffer Counters { uint counters[5]; };

uniform int u_width;
uniform int u_height;
uniform int u_parallel;
uniform int u_linear;
uniform int u_mode;           // 0 plain (no proxy), 1 vertex directions, 2 nearest rays
uniform int u_occlusion;
uniform int u_select_misses;
uniform uint u_triangles;     // positional triangles
uniform int u_grid_level;
uniform uint u_max_steps;
uniform int u_sphere_width;   // directional cells per row
uniform uint u_sphere_cells;

const uint kNone = 0xFFFFFFFFu;
const double kTieTolerance = 1e-12LF;
const double kGrazingCosine = 0.05LF;
const int kSelectedRays = 4;

dvec3 P3(int i) { return dvec3(params[i], params[i + 1], params[i + 2]); }
dvec3 centre_() { return P3(0); }
double radius_() { return params[3]; }

dvec3 unit_vertex(uint v) { return dvec3(unit_vertices[3u * v], unit_vertices[3u * v + 1u], unit_vertices[3u * v + 2u]); }

// ---- the proxy (MeshIntersector::traverse)

bool ray_box(dvec3 o, dvec3 inv, uint n, double t_min, double t_max, out double entry) {
  double a = t_min, b = t_max;
  for (int k = 0; k < 3; ++k) {
    double tn = (nodes[8u * n + uint(k)] - o[k]) * inv[k];
    double tf = (nodes[8u * n + 3u + uint(k)] - o[k]) * inv[k];
    if (tn > tf) { double t = tn; tn = tf; tf = t; }
    if (tn > a) a = tn;
    if (tf < b) b = tf;
  }
  entry = a;
  return a <= b;
}

bool ray_triangle(dvec3 o, dvec3 d, uint i, out double t) {
  const double kEdge = 1e-12LF;
  dvec3 a = dvec3(leaves[10u * i], leaves[10u * i + 1u], leaves[10u * i + 2u]);
  dvec3 e1 = dvec3(leaves[10u * i + 3u], leaves[10u * i + 4u], leaves[10u * i + 5u]);
  dvec3 e2 = dvec3(leaves[10u * i + 6u], leaves[10u * i + 7u], leaves[10u * i + 8u]);
  t = 0.0LF;
  dvec3 pv = cross(d, e2);
  double det = dot(e1, pv);
  if (det == 0.0LF || isinf(det) || isnan(det)) return false;
  double inv = 1.0LF / det;
  dvec3 tv = o - a;
  double u = dot(tv, pv) * inv;
  if (u < -kEdge || u > 1.0LF + kEdge) return false;
  dvec3 qv = cross(tv, e1);
  double v = dot(d, qv) * inv;
  if (v < -kEdge || u + v > 1.0LF + kEdge) return false;
  t = dot(e2, qv) * inv;
  return !isinf(t) && !isnan(t);
}

// The closest hit with t in (t_min, t_max), ties to the lower triangle (any_hit: the first
// found). Returns the leaf entry, or kNone.
uint traverse(dvec3 o, dvec3 d, double t_min, double t_max, bool any_hit, out double best) {
  best = t_max;
  if (!(t_min < t_max)) return kNone;
  dvec3 inv;
  for (int k = 0; k < 3; ++k)
    inv[k] = d[k] != 0.0LF ? 1.0LF / d[k] : ((unpackDouble2x32(d[k]).y >> 31) != 0u ? -1e300LF : 1e300LF);
  uint best_tri = kNone, best_leaf = kNone;
  uint stack[128];
  int top = 0;
  double entry;
  if (!ray_box(o, inv, 0u, t_min, best, entry)) return kNone;
  stack[top++] = 0u;
  while (top > 0) {
    uint n = stack[--top];
    uint first = uint(nodes[8u * n + 6u]), count = uint(nodes[8u * n + 7u]);
    if (count > 0u) {
      for (uint i = first; i < first + count; ++i) {
        double th;
        if (!ray_triangle(o, d, i, th)) continue;
        uint tri = uint(leaves[10u * i + 9u]);
        if (!(th > t_min) || th > best) continue;
        if (th == best && tri > best_tri) continue;
        if (any_hit) {
          if (th < t_max) return i;
          continue;
        }
        if (th == t_max) continue;
        best = th;
        best_tri = tri;
        best_leaf = i;
      }
      continue;
    }
    uint left = n + 1u, right = first;
    double el, er;
    bool hl = ray_box(o, inv, left, t_min, best, el);
    bool hr = ray_box(o, inv, right, t_min, best, er);
    if (hl && hr && top + 2 <= 128) {
      stack[top++] = el <= er ? right : left;
      stack[top++] = el <= er ? left : right;
    } else if (hl && top < 128) {
      stack[top++] = left;
    } else if (hr && top < 128) {
      stack[top++] = right;
    }
  }
  return best_leaf;
}

dvec3 leaf_normal(uint i) {
  dvec3 e1 = dvec3(leaves[10u * i + 3u], leaves[10u * i + 4u], leaves[10u * i + 5u]);
  dvec3 e2 = dvec3(leaves[10u * i + 6u], leaves[10u * i + 7u], leaves[10u * i + 8u]);
  dvec3 nv = cross(e1, e2);
  double len = length(nv);
  return len > 0.0LF ? nv / len : dvec3(0.0LF);
}

double occlusion_tolerance() { return params[24]; }

// Field::ray_through's and nearest_rays' test: does the proxy block the segment p -> x?
bool blocked(dvec3 p, dvec3 x) {
  double tol = occlusion_tolerance();
  dvec3 seg = x - p;
  double len = length(seg);
  double unused;
  return len > 2.0LF * tol && traverse(p, seg, tol / len, 1.0LF - tol / len, true, unused) != kNone;
}

// ---- the positional triangle (reader/src/triangle_locator.cpp)

dvec3 edge_sides(uint t, dvec3 d) {
  dvec3 a = unit_vertex(locator[8u * t]), b = unit_vertex(locator[8u * t + 1u]), c = unit_vertex(locator[8u * t + 2u]);
  double s = locator[8u * t + 6u] != 0u ? 1.0LF : -1.0LF;
  return dvec3(s * dot(cross(a, b), d), s * dot(cross(b, c), d), s * dot(cross(c, a), d));
}

bool walk(uint t, dvec3 d, out uint found) {
  uint came_from = kNone;
  found = t;
  for (uint step = 0u; step <= u_max_steps; ++step) {
    dvec3 s = edge_sides(t, d);
    int worst = -1;
    double worst_value = 0.0LF;
    for (int e = 0; e < 3; ++e) {
      if (s[e] < worst_value && locator[8u * t + 3u + uint(e)] != came_from) {
        worst_value = s[e];
        worst = e;
      }
    }
    if (worst < 0) {
      found = t;
      return min(min(s.x, s.y), s.z) >= -kTieTolerance;
    }
    uint next = locator[8u * t + 3u + uint(worst)];
    if (next == kNone) return false;
    came_from = t;
    t = next;
  }
  return false;
}

// p's triangle: its vertices and barycentric weights (TriangleLocator::locate and hit).
void locate_triangle(dvec3 direction, out uvec3 verts, out dvec3 weights) {
  dvec3 d = normalize(direction);
  ivec2 cell = locate(d, u_grid_level);
  uint t;
  if (!walk(locator[8u * u_triangles + uint(cell.x * (4 << u_grid_level) + cell.y)], d, t)) {
    double best = -1e308LF;
    t = 0u;
    for (uint i = 0u; i < u_triangles; ++i) {
      dvec3 c = unit_vertex(locator[8u * i]) + unit_vertex(locator[8u * i + 1u]) + unit_vertex(locator[8u * i + 2u]);
      if (dot(c, d) <= 0.0LF) continue;
      dvec3 s = edge_sides(i, d);
      double m = min(min(s.x, s.y), s.z);
      if (m > best) { best = m; t = i; }
    }
  }
  verts = uvec3(locator[8u * t], locator[8u * t + 1u], locator[8u * t + 2u]);
  dvec3 s = edge_sides(t, d);
  dvec3 w = dvec3(max(0.0LF, s.y), max(0.0LF, s.z), max(0.0LF, s.x));
  double sum = w.x + w.y + w.z;
  if (!(sum > 0.0LF) || isinf(sum)) {
    int best = 0;
    double best_cos = -2.0LF;
    for (int i = 0; i < 3; ++i) {
      double c = dot(normalize(unit_vertex(verts[i])), d);
      if (c > best_cos) { best_cos = c; best = i; }
    }
    weights = dvec3(0.0LF);
    weights[best] = 1.0LF;
    return;
  }
  weights = w / sum;
}

// ---- one pixel
//
// Mesa inlines every call, so each call site of the traversal, the locator or the decoder is
// one more copy for llvmpipe's LLVM to compile: with a site per case this shader took ~50 s
// to compile. So main() runs the CPU's cascade (ray selection, else vertex directions, else
// the plain lookup) as stages of one loop, with one occlusion loop and one sampling loop.

uint code(double v) { return uint(clamp(floor(v + 0.5LF), 0.0LF, 255.0LF)); }

// The current stage's candidates, best first: vertex, cell (rays: row << 16 | col) or
// direction (vertices, plain), penalty (rays) or barycentric weight.
double cand_penalty[MAX_CANDIDATES];
uint cand_vertex[MAX_CANDIDATES];
uint cand_cell[MAX_CANDIDATES];
dvec3 cand_dir[3];

bool before(int a, double pb, uint vb, uint cb) {
  if (cand_penalty[a] != pb) return cand_penalty[a] < pb;
  if (cand_vertex[a] != vb) return cand_vertex[a] < vb;
  return cand_cell[a] < cb;  // row << 16 | col: row first, then col
}

// The vertex nearest the unit direction u: a greedy walk over the mesh, ties to the lower index.
uint nearest_vertex(dvec3 u, uint at) {
  double best = dot(unit_vertex(at), u);
  for (;;) {
    uint next = at;
    for (uint k = ring[at]; k < ring[at + 1u]; ++k) {
      uint nb = ring[k];
      double dn = dot(unit_vertex(nb), u);
      if (dn > best || (dn == best && nb < next)) {
        best = dn;
        next = nb;
      }
    }
    if (next == at) return at;
    at = next;
  }
}

// kNearestRays' candidates about the pixel's cell (nearest_rays in viewer/
// depth_corrected_view.cpp), sorted by penalty; returns how many.
int ray_candidates(dvec3 omega, dvec3 x, dvec3 normal) {
  bool has_normal = dot(normal, normal) > 0.5LF;
  ivec2 c0 = locate(omega, u_level);
  uint slot = 2u * uint(c0.x * u_sphere_width + c0.y) + (has_normal ? 0u : 1u);
  uint offset = candidates[2u * slot], count = candidates[2u * slot + 1u];
  double angle_penalty = params[26];
  dvec3 rel_x = x - centre_();
  double r = radius_();
  double rel_x2 = dot(rel_x, rel_x) - r * r;
  int n = 0;
  uint walk_at = kNone;
  for (uint i = 0u; i < count; ++i) {
    uint e = offset + i;
    dvec3 c = dvec3(centres[3u * e], centres[3u * e + 1u], centres[3u * e + 2u]);
    double b = dot(rel_x, c);
    double disc = b * b - rel_x2;
    if (!(disc > 0.0LF)) continue;
    double s = b + sqrt(disc);
    dvec3 q = rel_x - s * c;
    if (walk_at == kNone) {
      ivec2 g = locate(q, u_grid_level);
      walk_at = locator[8u * locator[8u * u_triangles + uint(g.x * (4 << u_grid_level) + g.y)]];
    }
    walk_at = nearest_vertex(q / r, walk_at);
    // GLSL has no double acos: the angle in float (a penalty, not a position).
    double angle_cost = angle_penalty > 0.0LF
        ? angle_penalty * abs(s) * double(acos(float(clamp(dot(c, omega), -1.0LF, 1.0LF)))) : 0.0LF;
    dvec3 rel = rel_x - r * unit_vertex(walk_at);
    double cn = has_normal ? dot(c, normal) : 0.0LF;
    double dist;
    if (abs(cn) > kGrazingCosine) dist = length(rel - (dot(rel, normal) / cn) * c);
    else dist = length(rel - dot(rel, c) * c) / (has_normal ? kGrazingCosine : 1.0LF);
    double pen = dist + angle_cost;
    uint cell = candidates[4u * u_sphere_cells + e];
    int j = n;
    for (; j > 0 && !before(j - 1, pen, walk_at, cell); --j) {
      cand_penalty[j] = cand_penalty[j - 1];
      cand_vertex[j] = cand_vertex[j - 1];
      cand_cell[j] = cand_cell[j - 1];
    }
    cand_penalty[j] = pen;
    cand_vertex[j] = walk_at;
    cand_cell[j] = cell;
    ++n;
  }
  return n;
}

void main() {
  int px = int(gl_GlobalInvocationID.x), py = int(gl_GlobalInvocationID.y);
  if (px >= u_width || py >= u_height) return;
  uint at = uint(py * u_width + px);
  dvec4 bg = dvec4(params[27], params[28], params[29], params[30]);
  pixels[at] = code(bg.x) | (code(bg.y) << 8u) | (code(bg.z) << 16u) | (code(bg.w) << 24u);
  // Camera::ray in the model frame: origin, then forward, right and up (the model
  // transform's linear part applied, not normalised), then the image-plane scales.
  double nx = 2.0LF * (double(px) + 0.5LF) / double(u_width) - 1.0LF;
  double ny = 1.0LF - 2.0LF * (double(py) + 0.5LF) / double(u_height);
  dvec3 om = P3(4), dm;
  if (u_parallel != 0) {
    om += P3(10) * (nx * params[20]) + P3(13) * (ny * params[21]);
    dm = normalize(P3(7));
  } else {
    dm = normalize(P3(7) + P3(10) * (nx * params[18]) + P3(13) * (ny * params[19]));
  }
  dvec3 rel = om - centre_();
  double r = radius_();
  double b = dot(rel, dm), c = dot(rel, rel) - r * r;
  double disc = b * b - c;
  if (!(disc > 0.0LF) || c <= 0.0LF) return;
  double t_entry = -b - sqrt(disc);
  if (!(t_entry > 0.0LF)) return;
  atomicAdd(counters[0], 1u);
  dvec3 p = om + t_entry * dm;
  uint leaf = kNone;
  double t_hit = 0.0LF;
  if (u_mode != 0) leaf = traverse(om, dm, 0.0LF, 1e308LF, false, t_hit);
  bool hit = leaf != kNone;
  // Where the blended rays must meet: the proxy's point, or for a ray that misses it the
  // exit from the sphere (ray selection of rays that miss the proxy too).
  dvec3 x = hit ? om + t_hit * dm : om + (-b + sqrt(disc)) * dm;

  // Stage 2: ray selection, 1: vertex directions through x, 0: the plain lookup.
  int stage = (hit && u_mode == 2) || (!hit && u_select_misses != 0) ? 2 : (hit ? 1 : 0);
  bool have_triangle = false;
  uvec3 tri_vertices = uvec3(0u);
  dvec3 tri_weights = dvec3(0.0LF);
  int chosen[MAX_CANDIDATES];
  int kept = 0;
  double weights[4] = double[4](0.0LF, 0.0LF, 0.0LF, 0.0LF);
  uint dropped = 0u;
  for (int attempt = 0; attempt < 3; ++attempt) {
    if (stage != 2 && !have_triangle) {
      locate_triangle(p - centre_(), tri_vertices, tri_weights);
      have_triangle = true;
    }
    int n = 0, limit = 3;
    bool test = false;
    if (stage == 2) {
      n = ray_candidates(dm, x, hit ? leaf_normal(leaf) : dvec3(0.0LF));
      limit = kSelectedRays;
      test = !hit || u_occlusion != 0;
    } else {
      for (int k = 0; k < 3; ++k) {
        if (tri_weights[k] == 0.0LF) continue;
        cand_vertex[n] = tri_vertices[k];
        cand_penalty[n] = tri_weights[k];
        dvec3 d = x - (centre_() + r * unit_vertex(tri_vertices[k]));
        double len = length(d);
        // The line through the vertex and x, travelling the way the viewing ray does.
        cand_dir[n] = stage == 1 && len > 0.0LF ? (dot(d, dm) >= 0.0LF ? d / len : -d / len) : dm;
        ++n;
      }
      test = stage == 1 && u_occlusion != 0;
    }
    // The first `limit` candidates whose segment to x the proxy does not block.
    kept = 0;
    int next = 0;
    uint blocked_here = 0u;
    for (; next < n && kept < limit; ++next) {
      if (test && blocked(centre_() + r * unit_vertex(cand_vertex[next]), x)) {
        ++blocked_here;
        continue;
      }
      chosen[kept++] = next;
    }
    if (stage == 2) {
      dropped += blocked_here;
      if (kept > 0) {
        // ULR weights; the next candidate's penalty (occluded or not) is the threshold.
        double threshold = next < n ? cand_penalty[next] : cand_penalty[chosen[kept - 1]] * 1.5LF;
        double eps = 1e-9LF * r;
        for (int i = 0; i < kept; ++i) {
          double pen = cand_penalty[chosen[i]];
          double w = (1.0LF - pen / max(threshold, eps)) / max(pen, eps);
          if (!(w > 0.0LF)) w = i == 0 ? 1.0LF : 0.0LF;  // equal penalties: the first alone
          weights[i] = w;
        }
        atomicAdd(counters[hit ? 1 : 2], 1u);
        break;
      }
      stage = hit ? 1 : 0;
      continue;
    }
    if (stage == 1) {
      if (kept > 0) {
        dropped += blocked_here;
        for (int i = 0; i < kept; ++i) weights[i] = cand_penalty[chosen[i]];
        atomicAdd(counters[1], 1u);
        break;
      }
      atomicAdd(counters[3], 1u);  // every vertex occluded: the plain lookup
      stage = 0;
      continue;
    }
    for (int i = 0; i < kept; ++i) weights[i] = cand_penalty[chosen[i]];
    if (!hit && u_mode != 0) atomicAdd(counters[2], 1u);
    break;
  }
  if (dropped > 0u) atomicAdd(counters[4], dropped);

  // The blend: ray selection sums raw weights and divides at the end (nearest_rays); the
  // vertex blends normalise first (Field::Impl::blend). Straight alpha weights colour by alpha.
  bool straight = u_alpha_mode == 1;
  bool normalise_first = stage != 2;
  double total = 0.0LF;
  for (int i = 0; i < kept; ++i) total += weights[i];
  dvec4 acc = dvec4(0.0LF);
  double colour_weight = 0.0LF;
  for (int i = 0; i < kept; ++i) {
    if (weights[i] == 0.0LF) continue;
    int k = chosen[i];
    double w = normalise_first ? weights[i] / total : weights[i];
    if (stage == 2) {
      st_cells[0] = ivec2(int(cand_cell[k] >> 16), int(cand_cell[k] & 0xFFFFu));
      st_weights[0] = 1.0;
      st_count = 1;
    } else if (u_linear != 0) {
      stencil(cand_dir[k], u_level);
    } else {
      st_cells[0] = locate(cand_dir[k], u_level);
      st_weights[0] = 1.0;
      st_count = 1;
    }
    uvec4 sample_ = blend_stencil(cand_vertex[k]);
    double wc = straight ? w * double(sample_.w) / 255.0LF : w;
    acc.xyz += wc * dvec3(sample_.xyz);
    acc.w += w * double(sample_.w);
    colour_weight += wc;
  }
  dvec3 rgb = straight ? (colour_weight > 0.0LF ? acc.xyz / colour_weight : dvec3(0.0LF))
                       : (normalise_first ? acc.xyz : acc.xyz / total);
  uvec4 s = uvec4(code(rgb.x), code(rgb.y), code(rgb.z), code(normalise_first ? acc.w : acc.w / total));
  uvec4 o;
  if (u_channels == 3) {
    o = uvec4(s.xyz, 255u);
  } else {
    double a = double(s.w) / 255.0LF;
    dvec3 src = straight ? dvec3(s.xyz) * a : dvec3(s.xyz);
    o = uvec4(code(src.x + (1.0LF - a) * bg.x), code(src.y + (1.0LF - a) * bg.y), code(src.z + (1.0LF - a) * bg.z),
              code(double(s.w) + (1.0LF - a) * bg.w));
  }
  pixels[at] = o.x | (o.y << 8u) | (o.z << 16u) | (o.w << 24u);
}
)GLSL";

}  // namespace slf::gpu_shader
