#include "converters/inputs.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <regex>

#include <glm/geometric.hpp>
#include <nlohmann/json.hpp>

#include "converters/slab_geometry.h"
#include "converters/text_tokens.h"
#include "format/core/file_io.h"
#include "format/core/path.h"

namespace slf {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

std::string quoted(const std::string& p) { return "'" + p + "'"; }

SlabQuad square(const glm::dvec3& p, const glm::dvec3& a, const glm::dvec3& b, double w) {
  const glm::dvec3 c[4] = {p - a * w - b * w, p + a * w - b * w, p + a * w + b * w, p - a * w + b * w};
  const double st[4][2] = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  SlabQuad q;
  for (int i = 0; i < 4; ++i) q[i] = SlabCorner{c[i].x, c[i].y, c[i].z, 1.0, st[i][0], st[i][1]};
  return q;
}

bool face_normal(const std::string& face, glm::dvec3* n) {
  static const std::map<std::string, glm::dvec3> faces = {{"+x", {1, 0, 0}}, {"-x", {-1, 0, 0}}, {"+y", {0, 1, 0}},
                                                         {"-y", {0, -1, 0}}, {"+z", {0, 0, 1}}, {"-z", {0, 0, -1}}};
  auto it = faces.find(face);
  if (it == faces.end()) return false;
  *n = it->second;
  return true;
}

// JSON field access with messages naming the JSON pointer.
struct JsonReader {
  std::string file;
  Status bad(const std::string& pointer, const std::string& what) const {
    return FormatError(quoted(file) + ": " + pointer + ": " + what);
  }
  StatusOr<double> number(const json& j, const std::string& ptr) const {
    if (!j.is_number()) return bad(ptr, "expected a number");
    double v = j.get<double>();
    if (!std::isfinite(v)) return bad(ptr, "expected a finite number");
    return v;
  }
  StatusOr<int> positive(const json& j, const std::string& ptr, int hi) const {
    if (!j.is_number_integer() || j.get<int64_t>() < 1 || j.get<int64_t>() > hi)
      return bad(ptr, "expected an integer in 1.." + std::to_string(hi));
    return int(j.get<int64_t>());
  }
  StatusOr<glm::dvec3> vec3(const json& j, const std::string& ptr) const {
    if (!j.is_array() || j.size() != 3) return bad(ptr, "expected [x, y, z]");
    glm::dvec3 v;
    for (int i = 0; i < 3; ++i) {
      SLF_ASSIGN_OR_RETURN(v[i], number(j[size_t(i)], ptr + "/" + std::to_string(i)));
    }
    return v;
  }
  Status pair(const json& j, const std::string& ptr, int hi, int* a, int* b) const {
    if (!j.is_array() || j.size() != 2) return bad(ptr, "expected [n, m]");
    SLF_ASSIGN_OR_RETURN(*a, positive(j[0], ptr + "/0", hi));
    SLF_ASSIGN_OR_RETURN(*b, positive(j[1], ptr + "/1", hi));
    return Status::Ok();
  }
  StatusOr<SlabFormat> format(const json& parent, const std::string& ptr) const {
    if (!parent.contains("format")) return SlabFormat::kRgb;
    const json& f = parent["format"];
    if (f == "RGB" || f == "rgb") return SlabFormat::kRgb;
    if (f == "RGBA" || f == "rgba") return SlabFormat::kRgba;
    return bad(ptr + "/format", "expected \"RGB\" or \"RGBA\"");
  }
  Status quad(const json& j, const std::string& ptr, SlabQuad* q) const {
    if (!j.is_array() || j.size() != 4) return bad(ptr, "expected 4 corners [x, y, z, w, s, t]");
    for (size_t c = 0; c < 4; ++c) {
      const json& k = j[c];
      std::string p = ptr + "/" + std::to_string(c);
      if (!k.is_array() || k.size() != 6) return bad(p, "expected [x, y, z, w, s, t]");
      double* dst[6] = {&(*q)[c].x, &(*q)[c].y, &(*q)[c].z, &(*q)[c].w, &(*q)[c].s, &(*q)[c].t};
      for (size_t i = 0; i < 6; ++i) {
        SLF_ASSIGN_OR_RETURN(*dst[i], number(k[i], p + "/" + std::to_string(i)));
      }
    }
    return Status::Ok();
  }
};

template <typename E>
Status choice(const JsonReader& r, const json& parent, const char* key, const std::string& ptr,
              const std::vector<std::pair<const char*, E>>& options, E* out) {
  if (!parent.contains(key)) return Status::Ok();
  const json& v = parent[key];
  std::string names;
  for (const auto& [name, value] : options) {
    if (v == name) {
      *out = value;
      return Status::Ok();
    }
    names += (names.empty() ? "\"" : ", \"") + std::string(name) + "\"";
  }
  return r.bad(ptr + "/" + key, "expected one of " + names);
}

}  // namespace

SlabDescription cube_face_slab(const std::string& face, int id, const glm::dvec3& centre, double half_size,
                               double uv_distance, double uv_half_size) {
  glm::dvec3 n(0, 0, 1);
  face_normal(face, &n);
  glm::dvec3 up = std::fabs(n.y) > 0.5 ? glm::dvec3(0, 0, -n.y) : glm::dvec3(0, 1, 0);
  glm::dvec3 right = glm::cross(-n, up);
  SlabDescription d;
  d.id = id;
  d.uv = square(centre + n * uv_distance, right, up, uv_half_size);
  d.st = square(centre + n * half_size, right, up, half_size);
  return d;
}

StatusOr<std::vector<SlabDescription>> parse_slab_json(const std::string& path, SlabConventions* conventions,
                                                       std::string* image_root) {
  SLF_ASSIGN_OR_RETURN(auto bytes, read_file(path, 16 << 20));
  JsonReader r{path};
  json doc;
  try {
    doc = json::parse(bytes.begin(), bytes.end());
  } catch (const json::parse_error& e) {
    return FormatError(quoted(path) + ": invalid JSON at byte " + std::to_string(e.byte) + ": " + e.what());
  }
  if (!doc.is_object()) return r.bad("/", "expected an object");
  std::vector<SlabDescription> slabs;
  try {
    if (doc.contains("conventions")) {
      const json& c = doc["conventions"];
      if (!c.is_object()) return r.bad("/conventions", "expected an object");
      SLF_RETURN_IF_ERROR(choice<UvSampling>(r, c, "uv", "/conventions",
                                             {{"edges", UvSampling::kEdges}, {"cell-centres", UvSampling::kCellCentres}},
                                             &conventions->uv));
      SLF_RETURN_IF_ERROR(choice<StSampling>(r, c, "st", "/conventions",
                                             {{"pixel-centres", StSampling::kPixelCentres}, {"edges", StSampling::kEdges}},
                                             &conventions->st));
      SLF_RETURN_IF_ERROR(choice<RowOrder>(r, c, "rows", "/conventions",
                                           {{"top-first", RowOrder::kTopFirst}, {"bottom-first", RowOrder::kBottomFirst}},
                                           &conventions->rows));
      SLF_RETURN_IF_ERROR(choice<InfiniteUv>(r, c, "infinite_uv", "/conventions",
                                             {{"camera", InfiniteUv::kCameraDirection}, {"view", InfiniteUv::kViewDirection}},
                                             &conventions->infinite_uv));
    }
    if (doc.contains("image_root")) {
      if (!doc["image_root"].is_string()) return r.bad("/image_root", "expected a string");
      *image_root = doc["image_root"].get<std::string>();
    }
    if (doc.contains("cube")) {
      const json& c = doc["cube"];
      if (!c.is_object()) return r.bad("/cube", "expected an object");
      glm::dvec3 centre(0.0);
      if (c.contains("centre")) {
        SLF_ASSIGN_OR_RETURN(centre, r.vec3(c["centre"], "/cube/centre"));
      }
      if (!c.contains("half_size")) return r.bad("/cube/half_size", "missing");
      SLF_ASSIGN_OR_RETURN(double h, r.number(c["half_size"], "/cube/half_size"));
      if (!c.contains("uv_distance")) return r.bad("/cube/uv_distance", "missing");
      SLF_ASSIGN_OR_RETURN(double dist, r.number(c["uv_distance"], "/cube/uv_distance"));
      double w = dist;
      if (c.contains("uv_half_size")) {
        SLF_ASSIGN_OR_RETURN(w, r.number(c["uv_half_size"], "/cube/uv_half_size"));
      }
      if (!(h > 0)) return r.bad("/cube/half_size", "must be > 0");
      if (!(dist > h)) return r.bad("/cube/uv_distance", "must exceed half_size (the uv plane lies outside the cube)");
      if (!(w > 0)) return r.bad("/cube/uv_half_size", "must be > 0");
      int nu, nv, ns, nt;
      if (!c.contains("samples_uv")) return r.bad("/cube/samples_uv", "missing");
      if (!c.contains("samples_st")) return r.bad("/cube/samples_st", "missing");
      SLF_RETURN_IF_ERROR(r.pair(c["samples_uv"], "/cube/samples_uv", 4096, &nu, &nv));
      SLF_RETURN_IF_ERROR(r.pair(c["samples_st"], "/cube/samples_st", 1 << 15, &ns, &nt));
      SLF_ASSIGN_OR_RETURN(SlabFormat format, r.format(c, "/cube"));
      std::vector<std::string> faces = {"+x", "-x", "+y", "-y", "+z", "-z"};
      if (c.contains("faces")) {
        if (!c["faces"].is_array() || c["faces"].empty()) return r.bad("/cube/faces", "expected a non-empty array");
        faces.clear();
        for (size_t i = 0; i < c["faces"].size(); ++i) {
          const json& f = c["faces"][i];
          glm::dvec3 n;
          if (!f.is_string() || !face_normal(f.get<std::string>(), &n))
            return r.bad("/cube/faces/" + std::to_string(i), "expected one of \"+x\" \"-x\" \"+y\" \"-y\" \"+z\" \"-z\"");
          if (std::find(faces.begin(), faces.end(), f.get<std::string>()) != faces.end())
            return r.bad("/cube/faces/" + std::to_string(i), "face given twice");
          faces.push_back(f.get<std::string>());
        }
      }
      std::string base = "{face}";
      if (c.contains("basename")) {
        if (!c["basename"].is_string()) return r.bad("/cube/basename", "expected a string");
        base = c["basename"].get<std::string>();
      }
      for (size_t i = 0; i < faces.size(); ++i) {
        SlabDescription d = cube_face_slab(faces[i], int(i), centre, h, dist, w);
        std::string tag = std::string(faces[i][0] == '+' ? "p" : "n") + faces[i][1];
        std::string b = base;
        auto at = b.find("{face}");
        if (at != std::string::npos) b.replace(at, 6, tag);
        else b += "_" + tag;
        d.basename = b;
        d.nu = nu;
        d.nv = nv;
        d.ns = ns;
        d.nt = nt;
        d.format = format;
        slabs.push_back(d);
      }
    }
    if (doc.contains("slabs")) {
      const json& list = doc["slabs"];
      if (!list.is_array()) return r.bad("/slabs", "expected an array");
      for (size_t i = 0; i < list.size(); ++i) {
        const json& s = list[i];
        std::string p = "/slabs/" + std::to_string(i);
        if (!s.is_object()) return r.bad(p, "expected an object");
        SlabDescription d;
        d.id = int(slabs.size());
        if (s.contains("id")) {
          if (!s["id"].is_number_integer() || s["id"].get<int64_t>() < 0 || s["id"].get<int64_t>() >= kLidMaxSlabId)
            return r.bad(p + "/id", "expected an integer in 0..29");
          d.id = int(s["id"].get<int64_t>());
        }
        if (!s.contains("basename") || !s["basename"].is_string()) return r.bad(p + "/basename", "expected a string");
        d.basename = s["basename"].get<std::string>();
        if (!s.contains("uv")) return r.bad(p + "/uv", "missing");
        if (!s.contains("st")) return r.bad(p + "/st", "missing");
        SLF_RETURN_IF_ERROR(r.quad(s["uv"], p + "/uv", &d.uv));
        SLF_RETURN_IF_ERROR(r.quad(s["st"], p + "/st", &d.st));
        if (!s.contains("samples_uv")) return r.bad(p + "/samples_uv", "missing");
        if (!s.contains("samples_st")) return r.bad(p + "/samples_st", "missing");
        SLF_RETURN_IF_ERROR(r.pair(s["samples_uv"], p + "/samples_uv", 4096, &d.nu, &d.nv));
        SLF_RETURN_IF_ERROR(r.pair(s["samples_st"], p + "/samples_st", 1 << 15, &d.ns, &d.nt));
        SLF_ASSIGN_OR_RETURN(d.format, r.format(s, p));
        slabs.push_back(d);
      }
    }
  } catch (const json::exception& e) {
    return FormatError(quoted(path) + ": " + e.what());
  }
  if (slabs.empty()) return r.bad("/", "no \"cube\" and no \"slabs\"");
  for (size_t i = 0; i < slabs.size(); ++i) {
    for (size_t j = 0; j < i; ++j)
      if (slabs[i].id == slabs[j].id) return r.bad("/slabs", "slab id " + std::to_string(slabs[i].id) + " is used twice");
    auto g = SlabGeometry::Create(slabs[i], *conventions);
    if (!g.ok()) return FormatError(quoted(path) + ": slab " + std::to_string(slabs[i].id) + ": " + g.status().message());
  }
  return slabs;
}

// ---- HCI -----------------------------------------------------------------------------------

namespace {

// "[section]" and "key = value" lines; '#' and ';' start comments.
StatusOr<std::map<std::string, std::string>> parse_ini(const std::string& path) {
  SLF_ASSIGN_OR_RETURN(auto bytes, read_file(path, 1 << 20));
  std::map<std::string, std::string> out;
  std::string section;
  std::string text(bytes.begin(), bytes.end());
  size_t pos = 0;
  int line = 0;
  auto trim = [](std::string s) {
    size_t a = s.find_first_not_of(" \t\r"), b = s.find_last_not_of(" \t\r");
    return a == std::string::npos ? std::string() : s.substr(a, b - a + 1);
  };
  while (pos <= text.size()) {
    size_t end = text.find('\n', pos);
    if (end == std::string::npos) end = text.size();
    std::string l = text.substr(pos, end - pos);
    pos = end + 1;
    ++line;
    size_t c = l.find_first_of("#;");
    if (c != std::string::npos) l = l.substr(0, c);
    l = trim(l);
    if (l.empty()) continue;
    if (l.front() == '[') {
      if (l.back() != ']') return FormatError(quoted(path) + " line " + std::to_string(line) + ": unterminated section name");
      section = trim(l.substr(1, l.size() - 2));
      continue;
    }
    size_t eq = l.find('=');
    if (eq == std::string::npos)
      return FormatError(quoted(path) + " line " + std::to_string(line) + ": expected key = value, got \"" + l + "\"");
    out[section + "." + trim(l.substr(0, eq))] = trim(l.substr(eq + 1));
    if (pos > text.size()) break;
  }
  return out;
}

StatusOr<double> ini_number(const std::map<std::string, std::string>& ini, const std::string& path,
                            const std::string& key) {
  auto it = ini.find(key);
  if (it == ini.end()) return NotFound(quoted(path) + ": missing " + key);
  double v;
  if (!parse_double(it->second, &v)) return FormatError(quoted(path) + ": " + key + ": expected a number, got \"" + it->second + "\"");
  return v;
}

Status fill_from_images(LightSlab& slab, const std::vector<std::vector<std::string>>& paths_uv, RowOrder rows,
                        const ImageLimits& limits) {
  const auto& d = slab.description();
  for (int u = 0; u < d.nu; ++u)
    for (int v = 0; v < d.nv; ++v) {
      const std::string& p = paths_uv[size_t(u)][size_t(v)];
      auto img = read_image(p, limits);
      if (!img.ok()) return img.status();
      Status st = slab.set_image(u, v, *img, rows);
      if (!st.ok()) return InvalidArgument(quoted(p) + ": " + st.message());
    }
  return Status::Ok();
}

SampleStorage storage_of(const Image& img) {
  return img.source_float ? SampleStorage::kF32 : img.source_bits > 8 ? SampleStorage::kU16 : SampleStorage::kU8;
}

}  // namespace

StatusOr<LightPack> load_hci(const std::string& folder, const HciOptions& o, const ImageLimits& limits) {
  const std::string cfg = (fs::path(folder) / "parameters.cfg").string();
  SLF_ASSIGN_OR_RETURN(auto ini, parse_ini(cfg));
  SLF_ASSIGN_OR_RETURN(double focal, ini_number(ini, cfg, "intrinsics.focal_length_mm"));
  SLF_ASSIGN_OR_RETURN(double sensor, ini_number(ini, cfg, "intrinsics.sensor_size_mm"));
  SLF_ASSIGN_OR_RETURN(double wpx, ini_number(ini, cfg, "intrinsics.image_resolution_x_px"));
  SLF_ASSIGN_OR_RETURN(double hpx, ini_number(ini, cfg, "intrinsics.image_resolution_y_px"));
  SLF_ASSIGN_OR_RETURN(double nx, ini_number(ini, cfg, "extrinsics.num_cams_x"));
  SLF_ASSIGN_OR_RETURN(double ny, ini_number(ini, cfg, "extrinsics.num_cams_y"));
  SLF_ASSIGN_OR_RETURN(double baseline, ini_number(ini, cfg, "extrinsics.baseline_mm"));
  SLF_ASSIGN_OR_RETURN(double focus, ini_number(ini, cfg, "extrinsics.focus_distance_m"));
  auto bad = [&](const std::string& key, const std::string& what) { return FormatError(quoted(cfg) + ": " + key + ": " + what); };
  if (!(focal > 0)) return bad("focal_length_mm", "must be > 0");
  if (!(sensor > 0)) return bad("sensor_size_mm", "must be > 0");
  if (!(focus > 0)) return bad("focus_distance_m", "must be > 0");
  if (!(baseline > 0)) return bad("baseline_mm", "must be > 0");
  if (!(o.scale > 0) || !std::isfinite(o.scale)) return InvalidArgument("HCI: scale must be finite and > 0");
  for (auto [key, v] : {std::pair{"num_cams_x", nx}, {"num_cams_y", ny}})
    if (!(v >= 2 && v <= 4096 && v == std::floor(v))) return bad(key, "must be an integer in 2..4096");
  for (auto [key, v] : {std::pair{"image_resolution_x_px", wpx}, {"image_resolution_y_px", hpx}})
    if (!(v >= 1 && v <= (1 << 15) && v == std::floor(v))) return bad(key, "must be an integer in 1..32768");

  SlabDescription d;
  d.id = 0;
  d.basename = "input_Cam";
  d.nu = int(nx);
  d.nv = int(ny);
  d.ns = int(wpx);
  d.nt = int(hpx);
  const double s = o.scale;
  const double hx = 0.5 * (nx - 1) * baseline / 1000.0 * s, hy = 0.5 * (ny - 1) * baseline / 1000.0 * s;
  const double span = sensor / focal * focus * s;  // the larger image side on the focus plane
  const double m = std::max(wpx, hpx);
  const double sx = 0.5 * span * wpx / m, sy = 0.5 * span * hpx / m;
  const double z = -focus * s;
  const double uvq[4][2] = {{-hx, -hy}, {hx, -hy}, {hx, hy}, {-hx, hy}};
  const double stq[4][2] = {{-sx, -sy}, {sx, -sy}, {sx, sy}, {-sx, sy}};
  const double tex[4][2] = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  for (int i = 0; i < 4; ++i) {
    d.uv[i] = SlabCorner{uvq[i][0], uvq[i][1], 0, 1, tex[i][0], tex[i][1]};
    d.st[i] = SlabCorner{stq[i][0], stq[i][1], z, 1, tex[i][0], tex[i][1]};
  }
  std::vector<std::vector<std::string>> paths(static_cast<size_t>(d.nu), std::vector<std::string>(static_cast<size_t>(d.nv)));
  for (int row = 0; row < d.nv; ++row)
    for (int col = 0; col < d.nu; ++col) {
      char name[32];
      std::snprintf(name, sizeof name, "input_Cam%03d.png", row * d.nu + col);
      int u = o.cols_rightward ? col : d.nu - 1 - col;
      int v = o.rows_downward ? d.nv - 1 - row : row;
      paths[size_t(u)][size_t(v)] = (fs::path(folder) / name).string();
    }
  for (const auto& col : paths)
    for (const auto& p : col)
      if (!fs::is_regular_file(p)) return NotFound(quoted(p) + ": missing view (parameters.cfg declares " +
                                                   std::to_string(d.nu) + "x" + std::to_string(d.nv) + " cameras)");
  SLF_ASSIGN_OR_RETURN(Image first, read_image(paths[0][0], limits));
  d.format = first.channels == 4 || first.channels == 2 ? SlabFormat::kRgba : SlabFormat::kRgb;
  SLF_ASSIGN_OR_RETURN(LightSlab slab, LightSlab::Create(d, storage_of(first)));
  SLF_RETURN_IF_ERROR(fill_from_images(slab, paths, RowOrder::kTopFirst, limits));
  LightPack pack;
  pack.origin = folder;
  pack.slabs.push_back(std::move(slab));
  return pack;
}

// ---- gantry --------------------------------------------------------------------------------

StatusOr<LightPack> load_gantry(const std::string& folder, const GantryOptions& o, const ImageLimits& limits) {
  if (!o.plane_distance || !(*o.plane_distance > 0) || !std::isfinite(*o.plane_distance))
    return InvalidArgument("gantry: give the reference-plane distance (> 0): the file names do not carry it");
  if (!o.plane_width || !(*o.plane_width > 0) || !std::isfinite(*o.plane_width))
    return InvalidArgument("gantry: give the width the images span on the reference plane (> 0)");
  if (!(o.scale > 0) || !std::isfinite(o.scale)) return InvalidArgument("gantry: scale must be finite and > 0");
  static const std::regex name(R"(out_(\d+)_(\d+)_([-+0-9.eE]+)_([-+0-9.eE]+)_?\.png)");
  struct View { int row, col; double x, y; std::string path; };
  std::vector<View> views;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(folder, ec)) {
    std::smatch m;
    std::string f = e.path().filename().string();
    if (!std::regex_match(f, m, name)) continue;
    View v;
    int64_t r, c;
    if (!parse_int64(m[1].str(), &r) || !parse_int64(m[2].str(), &c) || r > 4095 || c > 4095 ||
        !parse_double(m[3].str(), &v.y) || !parse_double(m[4].str(), &v.x))
      return FormatError(quoted(e.path().string()) + ": cannot read row, column, Y and X from the name");
    v.row = int(r);
    v.col = int(c);
    v.path = e.path().string();
    views.push_back(v);
  }
  if (ec) return IoError(quoted(folder) + ": " + ec.message());
  if (views.empty()) return NotFound(quoted(folder) + ": no out_RR_CC_Y_X_.png views");
  int rows = 0, cols = 0;
  for (const auto& v : views) {
    rows = std::max(rows, v.row + 1);
    cols = std::max(cols, v.col + 1);
  }
  if (rows < 2 || cols < 2) return InvalidArgument(quoted(folder) + ": need at least 2x2 views, found " +
                                                   std::to_string(cols) + "x" + std::to_string(rows));
  std::vector<const View*> grid(size_t(rows) * cols, nullptr);
  for (const auto& v : views) {
    int col = o.lawnmower && (v.row % 2 == 1) ? cols - 1 - v.col : v.col;
    auto& cell = grid[size_t(v.row) * cols + col];
    if (cell) return FormatError(quoted(v.path) + ": a second view for row " + std::to_string(v.row) + " column " + std::to_string(v.col));
    cell = &v;
  }
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c)
      if (!grid[size_t(r) * cols + c])
        return NotFound(quoted(folder) + ": no view for row " + std::to_string(r) + " column " + std::to_string(c) +
                        " of the " + std::to_string(cols) + "x" + std::to_string(rows) + " grid");
  auto at = [&](int r, int c) { return grid[size_t(r) * cols + c]; };
  const double ysign = o.flip_y ? -1.0 : 1.0;
  // The grid's axes from the named positions: u follows X, v follows Y.
  double x_first = 0, x_last = 0, y_first = 0, y_last = 0, xmin = 1e300, xmax = -1e300, ymin = 1e300, ymax = -1e300;
  for (int r = 0; r < rows; ++r) {
    x_first += at(r, 0)->x;
    x_last += at(r, cols - 1)->x;
  }
  for (int c = 0; c < cols; ++c) {
    y_first += ysign * at(0, c)->y;
    y_last += ysign * at(rows - 1, c)->y;
  }
  for (const auto& v : views) {
    xmin = std::min(xmin, v.x * o.scale);
    xmax = std::max(xmax, v.x * o.scale);
    ymin = std::min(ymin, ysign * v.y * o.scale);
    ymax = std::max(ymax, ysign * v.y * o.scale);
  }
  if (x_first == x_last || y_first == y_last || !(xmax > xmin) || !(ymax > ymin))
    return InvalidArgument(quoted(folder) + ": the named X/Y positions do not span a 2-D grid");
  const bool u_along_cols = x_last > x_first, v_along_rows = y_last > y_first;
  SLF_ASSIGN_OR_RETURN(Image first, read_image(at(0, 0)->path, limits));
  SlabDescription d;
  d.id = 0;
  d.basename = "out";
  d.nu = cols;
  d.nv = rows;
  d.ns = first.width;
  d.nt = first.height;
  d.format = first.channels == 4 || first.channels == 2 ? SlabFormat::kRgba : SlabFormat::kRgb;
  const double cx = 0.5 * (xmin + xmax), cy = 0.5 * (ymin + ymax);
  const double hw = 0.5 * *o.plane_width, hh = hw * first.height / first.width, z = -*o.plane_distance;
  const double uvq[4][2] = {{xmin, ymin}, {xmax, ymin}, {xmax, ymax}, {xmin, ymax}};
  const double stq[4][2] = {{cx - hw, cy - hh}, {cx + hw, cy - hh}, {cx + hw, cy + hh}, {cx - hw, cy + hh}};
  const double tex[4][2] = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  for (int i = 0; i < 4; ++i) {
    d.uv[i] = SlabCorner{uvq[i][0], uvq[i][1], 0, 1, tex[i][0], tex[i][1]};
    d.st[i] = SlabCorner{stq[i][0], stq[i][1], z, 1, tex[i][0], tex[i][1]};
  }
  std::vector<std::vector<std::string>> paths(static_cast<size_t>(cols), std::vector<std::string>(static_cast<size_t>(rows)));
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c) {
      int u = u_along_cols ? c : cols - 1 - c;
      int v = v_along_rows ? r : rows - 1 - r;
      paths[size_t(u)][size_t(v)] = at(r, c)->path;
    }
  SLF_ASSIGN_OR_RETURN(LightSlab slab, LightSlab::Create(d, storage_of(first)));
  SLF_RETURN_IF_ERROR(fill_from_images(slab, paths, RowOrder::kTopFirst, limits));
  LightPack pack;
  pack.origin = folder;
  pack.slabs.push_back(std::move(slab));
  return pack;
}

// ---- dispatch ------------------------------------------------------------------------------

const char* input_kind_name(InputKind k) {
  switch (k) {
    case InputKind::kLid: return "lid";
    case InputKind::kLif: return "lif";
    case InputKind::kJson: return "json";
    case InputKind::kHci: return "hci";
    case InputKind::kGantry: return "gantry";
    default: return "auto";
  }
}

StatusOr<InputKind> detect_input(const std::string& path) {
  std::error_code ec;
  if (fs::is_directory(path, ec)) {
    if (fs::is_regular_file(fs::path(path) / "parameters.cfg", ec)) return InputKind::kHci;
    static const std::regex name(R"(out_\d+_\d+_.*\.png)");
    for (const auto& e : fs::directory_iterator(path, ec))
      if (std::regex_match(e.path().filename().string(), name)) return InputKind::kGantry;
    return InvalidArgument(quoted(path) + ": a folder with neither parameters.cfg (HCI) nor out_RR_CC_Y_X_.png views (gantry)");
  }
  const std::string ext = lower_extension(path);
  if (ext == "lid") return InputKind::kLid;
  if (ext == "lif") return InputKind::kLif;
  if (ext == "json") return InputKind::kJson;
  if (!fs::exists(path, ec)) return NotFound(quoted(path) + ": no such file or folder");
  return InvalidArgument(quoted(path) + ": unknown input type (expected .lid, .lif, .json, an HCI or a gantry folder)");
}

StatusOr<LightPack> load_input(const std::string& path, const InputOptions& options) {
  InputKind kind = options.kind;
  if (kind == InputKind::kAuto) {
    SLF_ASSIGN_OR_RETURN(kind, detect_input(path));
  }
  LidLoadOptions lid = options.lid;
  if (options.conventions) lid.conventions = *options.conventions;
  StatusOr<LightPack> pack = Status(ErrorCode::kInternal, "no input");
  switch (kind) {
    case InputKind::kLid: pack = load_lid(path, lid); break;
    case InputKind::kLif: {
      LifReadOptions lif = options.lif;
      if (options.conventions) lif.conventions = *options.conventions;
      pack = read_lif(path, lif);
      break;
    }
    case InputKind::kJson: {
      std::string root;
      SlabConventions conv = lid.conventions;
      SLF_ASSIGN_OR_RETURN(auto slabs, parse_slab_json(path, &conv, &root));
      if (options.conventions) conv = *options.conventions;
      lid.conventions = conv;
      fs::path base = fs::path(path).parent_path();
      std::string dir = lid.image_root.empty() ? (base / root).string() : lid.image_root;
      pack = load_lid_slabs(slabs, dir, path, lid);
      break;
    }
    case InputKind::kHci: pack = load_hci(path, options.hci, lid.image_limits); break;
    case InputKind::kGantry: pack = load_gantry(path, options.gantry, lid.image_limits); break;
    default: return InvalidArgument("unknown input kind");
  }
  if (pack.ok() && options.conventions && kind != InputKind::kLid && kind != InputKind::kJson && kind != InputKind::kLif)
    pack->conventions = *options.conventions;
  return pack;
}

}  // namespace slf
