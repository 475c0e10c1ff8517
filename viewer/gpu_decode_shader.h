// The compute shader of viewer/gpu_decoder.h: one invocation per listed vertex finds the
// vertex's projection direction, locates it on the directional sphere (the octahedral map,
// in double precision, the same operations in the same order as format/geometry), decodes the
// sample(s) from the unit's tags, flag blocks, offsets, stream and colour table
// (spec/codec.md section 6) and writes the premultiplied RGBA8 colour the CPU path would.
// `precise` keeps the compiler from fusing multiply-adds that the CPU rounds apart.
#pragma once

namespace slf::gpu_shader {

// The shader is three strings given to glShaderSource together: kVersion, the decoding
// library (the unit buffers at bindings 0-2, the field's uniforms and the functions that
// locate, place and decode a sample) and a main part. GPU decoding's main (kDecodeMain, one
// invocation per listed vertex) and depth-corrected rendering's (viewer/
// gpu_depth_correct_shader.h, one per pixel) share the library.
inline constexpr const char* kVersion = "#version 450\n";

inline constexpr const char* kDecodeLibrary = R"GLSL(
layout(std430, binding = 0) readonly buffer UnitBytes { uint unit_bytes[]; };
// Per unit: byte offset of its tags, non-null subblocks, coefficient count, table byte offset.
layout(std430, binding = 1) readonly buffer UnitRecords { uvec4 unit_records[]; };
layout(std430, binding = 2) readonly buffer TableBytes { uint table_bytes[]; };

uniform int u_level;        // directional level L of the file
uniform int u_coarsening;   // level of detail m: cells of level L - m, Haar levels 3 .. m + 1
uniform int u_channels;     // 3 or 4
uniform int u_vq;
uniform int u_alpha_mode;   // 0 none, 1 straight, 2 premultiplied

uint read_byte(uint at) { return (unit_bytes[at >> 2] >> ((at & 3u) * 8u)) & 0xFFu; }
uint read_table_byte(uint at) { return (table_bytes[at >> 2] >> ((at & 3u) * 8u)) & 0xFFu; }

// ---- directional sphere (format/geometry/directional_sphere.cpp, octahedral map)

struct Cell { int row; int col; };

ivec2 cell_of_local(int base, int lr, int lc, int level) {
  int n = 1 << level;
  return ivec2((base & 2) != 0 ? n + lr : n - 1 - lr,
               ((base & 1) != 0 ? n + lc : n - 1 - lc) + ((base & 4) != 0 ? 2 * n : 0));
}

// i, j, k, upright
ivec4 lattice_cell(double a, double b, double c, int level) {
  int n = 1 << level;
  precise double scale = double(n);
  int i = int(floor(a * scale));
  int j = int(ceil(b * scale)) - 1;
  int kc = int(ceil(c * scale)) - 1;
  i = clamp(i, 0, n - 1);
  j = clamp(j, 0, n - 1 - i);
  bool upright = (i + j == n - 1) || kc >= n - 1 - i - j;
  int k = (upright ? n - 1 : n - 2) - i - j;
  return ivec4(i, j, k, upright ? 1 : 0);
}

ivec2 array_cell(int base, ivec4 lc, int level) {
  int half_ = 1 << level;
  int i = lc.x, j = lc.y, k = lc.z;
  int lr = 0, lcol = 0;
  for (int d = 0; d < level; ++d) {
    half_ >>= 1;
    int label;
    if (i >= half_) { label = 0; i -= half_; }
    else if (j >= half_) { label = 1; j -= half_; }
    else if (k >= half_) { label = 2; k -= half_; }
    else { label = 3; i = half_ - 1 - i; j = half_ - 1 - j; k = half_ - 1 - k; }
    lr = (lr << 1) | (label >> 1);
    lcol = (lcol << 1) | (label & 1);
  }
  return cell_of_local(base, lr, lcol, level);
}

// base, then (a, b, c) = (|z|, |x|, |y|) / (|x| + |y| + |z|)
int face_point(dvec3 direction, out dvec3 abc) {
  int base = (direction.x >= 0.0LF ? 1 : 0) | (direction.y >= 0.0LF ? 0 : 2) | (direction.z >= 0.0LF ? 0 : 4);
  dvec3 d = direction;
  double m = max(max(abs(d.x), abs(d.y)), abs(d.z));
  if (!(m >= ldexp(1.0LF, -500) && m <= ldexp(1.0LF, 500))) {
    int e;
    frexp(m, e);
    d = dvec3(ldexp(d.x, -(e - 1)), ldexp(d.y, -(e - 1)), ldexp(d.z, -(e - 1)));
  }
  precise double ax = abs(d.x), ay = abs(d.y), az = abs(d.z);
  precise double s = (ax + ay) + az;
  abc = dvec3(az / s, ax / s, ay / s);
  return base;
}

ivec2 locate(dvec3 direction, int level) {
  dvec3 abc;
  int base = face_point(direction, abc);
  return array_cell(base, lattice_cell(abc.x, abc.y, abc.z, level), level);
}

// ---- interpolation stencil (DirectionalSphere::stencil)

const int kAxisBit[3] = int[3](4, 1, 2);

ivec2 cell_at(int base, dvec3 p, int level) {
  for (int e = 0; e < 3; ++e) {
    if (p[e] >= 0.0LF) continue;
    base ^= kAxisBit[e];
    for (int o = 0; o < 3; ++o)
      if (o != e) p[o] += p[e];
    p[e] = -p[e];
    break;
  }
  precise double n = double(1 << level);
  return array_cell(base, lattice_cell(p.x / n, p.y / n, p.z / n, level), level);
}

ivec2 st_cells[4];
float st_weights[4];
int st_count;

void finish(ivec2 c[4], double w[4], int count) {
  precise double total = 0.0LF;
  for (int m = 0; m < count; ++m) {
    w[m] = (isnan(w[m]) || isinf(w[m])) ? 0.0LF : max(0.0LF, w[m]);
    total += w[m];
  }
  st_count = 0;
  if (!(total > 0.0LF)) {
    st_cells[0] = c[0];
    st_weights[0] = 1.0;
    st_count = 1;
    return;
  }
  precise float sum = 0.0;
  for (int m = 0; m < count; ++m) {
    float wt = float(w[m] / total);
    if (wt <= 0.0) continue;
    int slot = 0;
    while (slot < st_count && st_cells[slot] != c[m]) ++slot;
    if (slot == st_count) {
      st_cells[slot] = c[m];
      st_weights[slot] = 0.0;
      ++st_count;
    }
    st_weights[slot] += wt;
    sum += wt;
  }
  int largest = 0;
  for (int m = 1; m < st_count; ++m)
    if (st_weights[m] > st_weights[largest]) largest = m;
  st_weights[largest] += 1.0 - sum;
}

ivec3 lattice_corner(ivec4 lc, int m) {
  int i = lc.x, j = lc.y, k = lc.z;
  if (lc.w != 0) {
    if (m == 0) return ivec3(i + 1, j, k);
    if (m == 1) return ivec3(i, j + 1, k);
    return ivec3(i, j, k + 1);
  }
  if (m == 0) return ivec3(i, j + 1, k + 1);
  if (m == 1) return ivec3(i + 1, j, k + 1);
  return ivec3(i + 1, j + 1, k);
}

ivec2 hex_vertex(int base, ivec3 v, int e, double sign, int level) {
  const double t1 = 1.0LF / 3.0LF;
  dvec3 u = dvec3(t1, t1, t1);
  u[e] -= 1.0LF;
  precise dvec3 p = dvec3(double(v.x) + sign * u.x, double(v.y) + sign * u.y, double(v.z) + sign * u.z);
  return cell_at(base, p, level);
}

void stencil(dvec3 direction, int level) {
  dvec3 abc;
  int base = face_point(direction, abc);
  int n = 1 << level;
  precise dvec3 p = dvec3(abc.x * double(n), abc.y * double(n), abc.z * double(n));
  ivec4 lc = lattice_cell(abc.x, abc.y, abc.z, level);
  precise dvec3 lambda;
  if (lc.w != 0) lambda = dvec3(p.x - double(lc.x), p.y - double(lc.y), p.z - double(lc.z));
  else lambda = dvec3(double(lc.x + 1) - p.x, double(lc.y + 1) - p.y, double(lc.z + 1) - p.z);
  int m = 0;
  if (lambda[1] > lambda[m]) m = 1;
  if (lambda[2] > lambda[m]) m = 2;
  ivec3 v = lattice_corner(lc, m);
  precise dvec3 dv = dvec3(p.x - double(v.x), p.y - double(v.y), p.z - double(v.z));
  const double t1 = 1.0LF / 3.0LF, t2 = 2.0LF / 3.0LF;
  int axis = -1;
  for (int e = 0; e < 3; ++e)
    if (v[e] == n) axis = e;
  ivec2 c[4];
  double w[4];
  if (axis >= 0) {
    int pa = (axis + 1) % 3, qa = (axis + 2) % 3;
    double dp = max(0.0LF, dv[pa]), dq = max(0.0LF, dv[qa]);
    dvec3 g = dvec3(0.0LF), g1 = dvec3(0.0LF), g2 = dvec3(0.0LF);
    g[axis] = -t2; g[pa] = t1; g[qa] = t1;
    g1[axis] = -t1; g1[pa] = t2; g1[qa] = -t1;
    g2[axis] = -t1; g2[pa] = -t1; g2[qa] = t2;
    ivec2 ct = cell_at(base, dvec3(v) + g, level);
    ivec2 c1 = cell_at(base, dvec3(v) + g1, level);
    ivec2 c2 = cell_at(base, dvec3(v) + g2, level);
    int opposite = base ^ kAxisBit[pa] ^ kAxisBit[qa];
    dvec3 go = dvec3(0.0LF);
    go[axis] = double(v[axis]) - t2; go[pa] = t1; go[qa] = t1;
    ivec2 c3 = cell_at(opposite, go, level);
    bool near_p = dp >= dq;
    precise double alpha = near_p ? dp + 2.0LF * dq : dq + 2.0LF * dp;
    precise double beta = near_p ? dp - dq : dq - dp;
    precise double gamma = max(0.0LF, (1.0LF - alpha) - beta);
    c[0] = ct; w[0] = alpha + gamma / 4.0LF;
    c[1] = near_p ? c1 : c2; w[1] = beta + gamma / 4.0LF;
    c[2] = near_p ? c2 : c1; w[2] = gamma / 4.0LF;
    c[3] = c3; w[3] = gamma / 4.0LF;
    finish(c, w, 4);
    return;
  }
  double s = 1.0LF;
  for (int e = 0; e < 3; ++e)
    if (v[e] == 0 && (base & kAxisBit[e]) != (1 & kAxisBit[e])) s = -1.0LF;
  precise dvec3 mu = dvec3(t1 - s * dv.x, t1 - s * dv.y, t1 - s * dv.z);
  int low = 0;
  if (mu[1] < mu[low]) low = 1;
  if (mu[2] < mu[low]) low = 2;
  if (mu[low] >= 0.0LF) {
    for (int e = 0; e < 3; ++e) { c[e] = hex_vertex(base, v, e, s, level); w[e] = mu[e]; }
    c[3] = ivec2(0); w[3] = 0.0LF;
    finish(c, w, 3);
    return;
  }
  int e1 = (low + 1) % 3, e2 = (low + 2) % 3;
  c[0] = hex_vertex(base, v, low, -s, level); w[0] = -3.0LF * mu[low];
  c[1] = hex_vertex(base, v, e1, s, level); w[1] = mu[e1] + 2.0LF * mu[low];
  c[2] = hex_vertex(base, v, e2, s, level); w[2] = mu[e2] + 2.0LF * mu[low];
  c[3] = ivec2(0); w[3] = 0.0LF;
  finish(c, w, 3);
}

// ---- units (format/codec/unit_layout.cpp, unit_codec.cpp)

// unit, row, col of texel (r, c) of vertex v's sphere
uvec3 place(uint v, ivec2 coarse) {
  ivec2 cell = coarse << u_coarsening;  // the aligned block's first texel (slf/lod.h)
  int w = 4 << u_level, h = 2 << u_level;
  if (w > 128) {
    int across = w / 128;
    int per = across * max(1, h / 128);
    int tile = (cell.x / 128) * across + cell.y / 128;
    return uvec3(v * uint(per) + uint(tile), uint(cell.x % 128), uint(cell.y % 128));
  }
  int across = 128 / w, down = max(1, 128 / h);
  uint per = uint(across * down);
  uint slot = v % per;
  return uvec3(v / per, (slot / uint(across)) * uint(h) + uint(cell.x), (slot % uint(across)) * uint(w) + uint(cell.y));
}

int coefficient[4];

void fetch(uvec4 rec, int row, int col, bool average) {
  for (int c = 0; c < 4; ++c) coefficient[c] = 0;
  uint tags = rec.x;
  uint ns = rec.y;
  uint tag = read_byte(tags + uint((row >> 3) * 16 + (col >> 3)));
  int bit = (row & 7) * 8 + (col & 7);
  if (tag == 0u && ns != 256u) return;
  uint slot = (tag - 1u) & 0xFFu;
  uint flags_at = tags + 256u + 8u * slot;
  uint lo = 0u, hi = 0u;
  for (uint b = 0u; b < 4u; ++b) {
    lo |= read_byte(flags_at + b) << (8u * b);
    hi |= read_byte(flags_at + 4u + b) << (8u * b);
  }
  bool set = bit < 32 ? ((lo >> uint(bit)) & 1u) != 0u : ((hi >> uint(bit - 32)) & 1u) != 0u;
  if (!set) return;
  uint rank = bit < 32 ? uint(bitCount(lo & ((1u << uint(bit)) - 1u)))
                       : uint(bitCount(lo)) + uint(bitCount(bit == 32 ? 0u : hi & ((1u << uint(bit - 32)) - 1u)));
  uint offsets_at = tags + 256u + 8u * ns;
  uint index = (read_byte(offsets_at + 2u * slot) | (read_byte(offsets_at + 2u * slot + 1u) << 8u)) + rank;
  uint stream_at = offsets_at + 2u * ns;
  for (int c = 0; c < u_channels; ++c) {
    uint e = u_vq != 0 ? read_table_byte(rec.w + read_byte(stream_at + index) * uint(u_channels) + uint(c))
                       : read_byte(stream_at + index * uint(u_channels) + uint(c));
    coefficient[c] = average ? int(e) : int(e) - (e >= 128u ? 256 : 0);
  }
}

uvec4 decode_pixel(uvec4 rec, int row, int col) {
  int v[4];
  fetch(rec, row >> 3, col >> 3, true);
  for (int c = 0; c < 4; ++c) v[c] = coefficient[c];
  for (int level = 3; level >= u_coarsening + 1; --level) {
    int i = row >> level, j = col >> level;
    int side = 128 >> level;
    int hl[4], lh[4], hh[4];
    fetch(rec, i, side + j, false);
    for (int c = 0; c < 4; ++c) hl[c] = coefficient[c];
    fetch(rec, side + i, j, false);
    for (int c = 0; c < 4; ++c) lh[c] = coefficient[c];
    fetch(rec, side + i, side + j, false);
    for (int c = 0; c < 4; ++c) hh[c] = coefficient[c];
    int sx = 1 - 2 * ((col >> (level - 1)) & 1);
    int sy = 1 - 2 * ((row >> (level - 1)) & 1);
    for (int c = 0; c < 4; ++c) v[c] += sx * hl[c] + sy * lh[c] + sx * sy * hh[c];
  }
  uvec4 out_ = uvec4(0u, 0u, 0u, 255u);
  for (int c = 0; c < u_channels; ++c) out_[c] = uint(clamp(v[c], 0, 255));
  return out_;
}

uvec4 sample_cell(uint vertex, ivec2 cell) {
  uvec3 at = place(vertex, cell);
  return decode_pixel(unit_records[at.x], int(at.y), int(at.z));
}

uint round_channel(float v) {
  float r = floor(v);
  if (v - r >= 0.5) r += 1.0;
  return uint(clamp(r, 0.0, 255.0));
}

// The samples of the stencil in st_cells / st_weights / st_count blended as Field does
// (straight alpha weighted by alpha, float, rounded half up); one cell of weight 1 gives its
// sample unchanged.
uvec4 blend_stencil(uint vertex) {
  bool straight = u_alpha_mode == 1;
  precise float acc0 = 0.0, acc1 = 0.0, acc2 = 0.0, acc3 = 0.0, colour_weight = 0.0;
  for (int k = 0; k < st_count; ++k) {
    uvec4 s = sample_cell(vertex, st_cells[k]);
    float w = st_weights[k];
    precise float wc = straight ? w * float(s.w) / 255.0 : w;
    acc0 += wc * float(s.x);
    acc1 += wc * float(s.y);
    acc2 += wc * float(s.z);
    acc3 += w * float(s.w);
    colour_weight += wc;
  }
  if (straight) {
    acc0 = colour_weight > 0.0 ? acc0 / colour_weight : 0.0;
    acc1 = colour_weight > 0.0 ? acc1 / colour_weight : 0.0;
    acc2 = colour_weight > 0.0 ? acc2 / colour_weight : 0.0;
  }
  return uvec4(round_channel(acc0), round_channel(acc1), round_channel(acc2),
               u_channels == 4 ? round_channel(acc3) : 255u);
}

// What Field::lookup returns for (vertex, omega): the file's channels (alpha 255 for RGB),
// nearest or blended over the interpolation stencil.
uvec4 lookup_sample(uint vertex, dvec3 omega, bool linear) {
  if (!linear) return sample_cell(vertex, locate(omega, u_level - u_coarsening));
  stencil(omega, u_level - u_coarsening);
  return blend_stencil(vertex);
}
)GLSL";

// One invocation per listed vertex: its projection direction, its sample, premultiplied for
// drawing, into the colour buffer.
inline constexpr const char* kDecodeMain = R"GLSL(
layout(local_size_x = 64) in;

layout(std430, binding = 3) readonly buffer Positions { double positions[]; };  // 3 per vertex
layout(std430, binding = 4) readonly buffer VertexList { uint vertex_list[]; };
layout(std430, binding = 5) buffer Colours { uint colours[]; };                // RGBA8 per vertex

// eye (field space), then forward (field space, normalised on the CPU; parallel projection).
// A buffer, not dvec3 uniforms: OSMesa does not export glUniform3d.
layout(std430, binding = 6) readonly buffer Frame { double frame_params[6]; };
uniform int u_parallel;
uniform int u_linear;
uniform uint u_count;       // entries of vertex_list

void main() {
  uint i = gl_GlobalInvocationID.x;
  if (i >= u_count) return;
  uint vertex = vertex_list[i];
  dvec3 u_eye = dvec3(frame_params[0], frame_params[1], frame_params[2]);
  dvec3 u_forward = dvec3(frame_params[3], frame_params[4], frame_params[5]);
  dvec3 omega;
  if (u_parallel != 0) {
    omega = u_forward;
  } else {
    precise dvec3 d = dvec3(positions[3u * vertex], positions[3u * vertex + 1u], positions[3u * vertex + 2u]) - u_eye;
    precise double len2 = (d.x * d.x + d.y * d.y) + d.z * d.z;
    precise double inv = 1.0LF / sqrt(len2);
    omega = dvec3(d.x * inv, d.y * inv, d.z * inv);
  }
  uvec4 px = lookup_sample(vertex, omega, u_linear != 0);
  // The renderer takes straight alpha (a premultiplied file is divided back out, as
  // ReaderColourSource does) and draws premultiplied (FieldRenderer::prepare).
  uint a = px.w;
  if (u_alpha_mode == 2 && a != 0u && a != 255u)
    for (int c = 0; c < 3; ++c) px[c] = min(255u, (px[c] * 255u + a / 2u) / a);
  if (u_channels == 4)
    for (int c = 0; c < 3; ++c) px[c] = (px[c] * a + 127u) / 255u;
  else
    a = 255u;
  colours[vertex] = px.x | (px.y << 8u) | (px.z << 16u) | (a << 24u);
}
)GLSL";

}  // namespace slf::gpu_shader
