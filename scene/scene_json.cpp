// Scene descriptions (JSON, spec/scene.md) into built scenes. Every field is checked; a
// message names the file and the field, e.g. "'head.json': volume.dims: expected 3
// integers in [2, 65536]".
#include <nlohmann/json.hpp>

#include <cmath>
#include <filesystem>
#include <limits>

#include "format/core/bytes.h"
#include "format/core/checked.h"
#include "format/core/file_io.h"
#include "scene/detail/scene_data.h"
#include "scene/scene.h"

namespace slf {
namespace {

using nlohmann::json;
using scene_detail::Light;
using scene_detail::SceneData;

class Fields {
 public:
  explicit Fields(std::string file) : file_(std::move(file)) {}

  Status error(const std::string& field, const std::string& what) const {
    return InvalidArgument("'" + file_ + "': " + field + ": " + what);
  }

  // Rejects keys the schema does not define: a misspelt effect must not be ignored silently.
  Status only(const json& obj, const std::string& where, std::initializer_list<const char*> keys) const {
    if (!obj.is_object()) return error(where.empty() ? "(top level)" : where, "expected an object");
    for (auto it = obj.begin(); it != obj.end(); ++it) {
      bool known = false;
      for (const char* k : keys) known = known || it.key() == k;
      if (!known) return error(join(where, it.key()), "unknown key");
    }
    return Status::Ok();
  }

  static std::string join(const std::string& where, const std::string& key) {
    return where.empty() ? key : where + "." + key;
  }

  Status number(const json& obj, const std::string& where, const char* key, double& out, double lo,
                double hi) const {
    if (!obj.contains(key)) return Status::Ok();
    const json& v = obj[key];
    if (!v.is_number() || !std::isfinite(v.get<double>()) || v.get<double>() < lo || v.get<double>() > hi)
      return error(join(where, key), "expected a number in [" + fmt(lo) + ", " + fmt(hi) + "], got " + v.dump());
    out = v.get<double>();
    return Status::Ok();
  }

  Status integer(const json& obj, const std::string& where, const char* key, int64_t& out, int64_t lo,
                 int64_t hi) const {
    if (!obj.contains(key)) return Status::Ok();
    const json& v = obj[key];
    if (!v.is_number_integer() || v.get<int64_t>() < lo || v.get<int64_t>() > hi)
      return error(join(where, key), "expected an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) +
                                         "], got " + v.dump());
    out = v.get<int64_t>();
    return Status::Ok();
  }

  Status boolean(const json& obj, const std::string& where, const char* key, bool& out) const {
    if (!obj.contains(key)) return Status::Ok();
    if (!obj[key].is_boolean()) return error(join(where, key), "expected true or false, got " + obj[key].dump());
    out = obj[key].get<bool>();
    return Status::Ok();
  }

  Status string(const json& obj, const std::string& where, const char* key, std::string& out) const {
    if (!obj.contains(key)) return Status::Ok();
    if (!obj[key].is_string()) return error(join(where, key), "expected a string, got " + obj[key].dump());
    out = obj[key].get<std::string>();
    return Status::Ok();
  }

  Status vec3(const json& obj, const std::string& where, const char* key, glm::dvec3& out, double lo,
              double hi) const {
    if (!obj.contains(key)) return Status::Ok();
    const json& v = obj[key];
    bool good = v.is_array() && v.size() == 3;
    for (size_t i = 0; good && i < 3; ++i)
      good = v[i].is_number() && std::isfinite(v[i].get<double>()) && v[i].get<double>() >= lo &&
             v[i].get<double>() <= hi;
    if (!good)
      return error(join(where, key), "expected 3 numbers in [" + fmt(lo) + ", " + fmt(hi) + "], got " + v.dump());
    out = {v[0].get<double>(), v[1].get<double>(), v[2].get<double>()};
    return Status::Ok();
  }

  // "colour" or "color": RGB in [0, 1].
  Status colour(const json& obj, const std::string& where, glm::vec3& out) const {
    const char* key = obj.contains("colour") ? "colour" : "color";
    glm::dvec3 c(out);
    SLF_RETURN_IF_ERROR(vec3(obj, where, key, c, 0.0, 1.0));
    out = glm::vec3(c);
    return Status::Ok();
  }

  const std::string& file() const { return file_; }

 private:
  static std::string fmt(double v) {
    std::ostringstream s;
    s << v;
    return s.str();
  }
  std::string file_;
};

std::string resolve(const std::string& base_dir, const std::string& path) {
  std::filesystem::path p(path);
  if (p.is_absolute() || base_dir.empty()) return path;
  return (std::filesystem::path(base_dir) / p).string();
}

Status parse_effects(const Fields& f, const json& root, EffectSet& e) {
  if (!root.contains("effects")) return Status::Ok();
  const json& j = root["effects"];
  SLF_RETURN_IF_ERROR(f.only(j, "effects", {"shading", "shadows", "transparency", "background"}));
  std::string shading = shading_model_name(e.shading);
  SLF_RETURN_IF_ERROR(f.string(j, "effects", "shading", shading));
  if (shading == "emissive") e.shading = ShadingModel::kEmissive;
  else if (shading == "lambert") e.shading = ShadingModel::kLambert;
  else if (shading == "phong") e.shading = ShadingModel::kPhong;
  else return f.error("effects.shading", "expected \"emissive\", \"lambert\" or \"phong\", got \"" + shading + "\"");
  SLF_RETURN_IF_ERROR(f.boolean(j, "effects", "shadows", e.shadows));
  SLF_RETURN_IF_ERROR(f.boolean(j, "effects", "transparency", e.transparency));
  if (j.contains("background")) {
    if (j["background"].is_boolean() && !j["background"].get<bool>()) {
      e.background = false;
    } else {
      glm::dvec3 c(0.0);
      SLF_RETURN_IF_ERROR(f.vec3(j, "effects", "background", c, 0.0, 1.0));
      e.background = true;
      e.background_colour = glm::vec3(c);
    }
  }
  return Status::Ok();
}

Status parse_lighting(const Fields& f, const json& root, SceneData& sd) {
  sd.lights = scene_detail::default_lights();
  if (!root.contains("lighting")) return Status::Ok();
  const json& j = root["lighting"];
  SLF_RETURN_IF_ERROR(f.only(j, "lighting", {"ambient", "lights"}));
  double ambient = sd.ambient;
  SLF_RETURN_IF_ERROR(f.number(j, "lighting", "ambient", ambient, 0.0, 1.0));
  sd.ambient = float(ambient);
  if (!j.contains("lights")) return Status::Ok();
  if (!j["lights"].is_array() || j["lights"].size() > 16)
    return f.error("lighting.lights", "expected an array of at most 16 lights");
  sd.lights.clear();
  for (size_t i = 0; i < j["lights"].size(); ++i) {
    const json& l = j["lights"][i];
    const std::string where = "lighting.lights[" + std::to_string(i) + "]";
    SLF_RETURN_IF_ERROR(f.only(l, where, {"direction", "colour", "color", "intensity"}));
    if (!l.contains("direction")) return f.error(where + ".direction", "missing");
    glm::dvec3 d(0.0);
    SLF_RETURN_IF_ERROR(f.vec3(l, where, "direction", d, -1e6, 1e6));
    if (!(glm::length(d) > 1e-12)) return f.error(where + ".direction", "must not be zero");
    glm::vec3 c(1.0f);
    SLF_RETURN_IF_ERROR(f.colour(l, where, c));
    double intensity = 1.0;
    SLF_RETURN_IF_ERROR(f.number(l, where, "intensity", intensity, 0.0, 1e3));
    sd.lights.push_back({glm::normalize(d), c * float(intensity)});
  }
  return Status::Ok();
}

Status parse_material(const Fields& f, const json& j, const std::string& where, scene_detail::SurfaceMaterial& m,
                      std::string* texture) {
  if (texture) {
    SLF_RETURN_IF_ERROR(f.only(j, where, {"colour", "color", "specular", "shininess", "opacity", "texture"}));
    SLF_RETURN_IF_ERROR(f.string(j, where, "texture", *texture));
  } else {
    SLF_RETURN_IF_ERROR(f.only(j, where, {"specular", "shininess"}));
  }
  SLF_RETURN_IF_ERROR(f.colour(j, where, m.colour));
  double spec = m.specular, shin = m.shininess, opacity = m.opacity;
  SLF_RETURN_IF_ERROR(f.number(j, where, "specular", spec, 0.0, 1.0));
  SLF_RETURN_IF_ERROR(f.number(j, where, "shininess", shin, 0.0, 10000.0));
  SLF_RETURN_IF_ERROR(f.number(j, where, "opacity", opacity, 0.0, 1.0));
  m.specular = float(spec);
  m.shininess = float(shin);
  m.opacity = float(opacity);
  return Status::Ok();
}

StatusOr<TransferFunction> parse_transfer_function(const Fields& f, const json& root) {
  if (!root.contains("transfer_function")) return TransferFunction::PhantomDefault();
  const json& j = root["transfer_function"];
  SLF_RETURN_IF_ERROR(f.only(j, "transfer_function", {"reference_length", "points"}));
  double ref = 0.1;
  SLF_RETURN_IF_ERROR(f.number(j, "transfer_function", "reference_length", ref, 1e-9, 1e9));
  if (!j.contains("points") || !j["points"].is_array() || j["points"].empty() || j["points"].size() > 256)
    return f.error("transfer_function.points", "expected an array of 1 to 256 points");
  std::vector<TransferFunction::Point> pts;
  for (size_t i = 0; i < j["points"].size(); ++i) {
    const json& p = j["points"][i];
    const std::string where = "transfer_function.points[" + std::to_string(i) + "]";
    SLF_RETURN_IF_ERROR(f.only(p, where, {"density", "colour", "color", "opacity", "sigma"}));
    TransferFunction::Point q;
    if (!p.contains("density")) return f.error(where + ".density", "missing");
    SLF_RETURN_IF_ERROR(f.number(p, where, "density", q.density, -1e30, 1e30));
    SLF_RETURN_IF_ERROR(f.colour(p, where, q.colour));
    if (p.contains("opacity") && p.contains("sigma")) return f.error(where, "give opacity or sigma, not both");
    SLF_RETURN_IF_ERROR(f.number(p, where, "opacity", q.opacity, 0.0, 1.0));
    if (p.contains("sigma")) {
      double sigma = 0.0;
      SLF_RETURN_IF_ERROR(f.number(p, where, "sigma", sigma, 0.0, 1e30));
      q.opacity = -std::expm1(-sigma * ref);
    }
    pts.push_back(q);
  }
  auto tf = TransferFunction::Create(std::move(pts), ref);
  if (!tf.ok()) return f.error("transfer_function", tf.status().message());
  return tf;
}

StatusOr<std::vector<Ellipsoid>> parse_ellipsoids(const Fields& f, const json& v) {
  if (!v.contains("ellipsoids") || !v["ellipsoids"].is_array() || v["ellipsoids"].empty() ||
      v["ellipsoids"].size() > size_t(scene_detail::EllipsoidModel::kMaxEllipsoids))
    return f.error("volume.ellipsoids", "expected an array of 1 to 64 ellipsoids");
  std::vector<Ellipsoid> out;
  for (size_t i = 0; i < v["ellipsoids"].size(); ++i) {
    const json& e = v["ellipsoids"][i];
    const std::string where = "volume.ellipsoids[" + std::to_string(i) + "]";
    SLF_RETURN_IF_ERROR(f.only(e, where, {"centre", "center", "semi_axes", "angle_deg", "value"}));
    Ellipsoid el;
    SLF_RETURN_IF_ERROR(f.vec3(e, where, e.contains("centre") ? "centre" : "center", el.centre, -1e6, 1e6));
    if (!e.contains("semi_axes")) return f.error(where + ".semi_axes", "missing");
    SLF_RETURN_IF_ERROR(f.vec3(e, where, "semi_axes", el.semi_axes, 1e-9, 1e6));
    SLF_RETURN_IF_ERROR(f.number(e, where, "angle_deg", el.angle_deg, -3600.0, 3600.0));
    SLF_RETURN_IF_ERROR(f.number(e, where, "value", el.value, -1e30, 1e30));
    out.push_back(el);
  }
  return out;
}

// Raw voxels: x fastest, then y, then z; unsigned unless "signed": true.
StatusOr<scene_detail::VoxelGrid> read_raw_volume(const Fields& f, const json& v, const std::string& base_dir,
                                                  const SceneLimits& limits) {
  SLF_RETURN_IF_ERROR(f.only(v, "volume", {"type", "path", "dims", "spacing", "bits", "endian", "signed",
                                           "header_bytes", "fit", "step", "skipping"}));
  std::string path;
  SLF_RETURN_IF_ERROR(f.string(v, "volume", "path", path));
  if (path.empty()) return f.error("volume.path", "missing");
  if (!v.contains("dims") || !v["dims"].is_array() || v["dims"].size() != 3)
    return f.error("volume.dims", "expected 3 integers in [2, 65536]");
  int dims[3];
  for (int k = 0; k < 3; ++k) {
    const json& d = v["dims"][k];
    if (!d.is_number_integer() || d.get<int64_t>() < 2 || d.get<int64_t>() > 65536)
      return f.error("volume.dims", "expected 3 integers in [2, 65536], got " + v["dims"].dump());
    dims[k] = int(d.get<int64_t>());
  }
  glm::dvec3 spacing(1.0);
  SLF_RETURN_IF_ERROR(f.vec3(v, "volume", "spacing", spacing, 1e-9, 1e9));
  int64_t bits = 8, header = 0;
  SLF_RETURN_IF_ERROR(f.integer(v, "volume", "bits", bits, 8, 16));
  if (bits != 8 && bits != 16) return f.error("volume.bits", "expected 8 or 16");
  std::string endian = "little";
  SLF_RETURN_IF_ERROR(f.string(v, "volume", "endian", endian));
  if (endian != "little" && endian != "big") return f.error("volume.endian", "expected \"little\" or \"big\"");
  bool is_signed = false;
  SLF_RETURN_IF_ERROR(f.boolean(v, "volume", "signed", is_signed));
  SLF_RETURN_IF_ERROR(f.integer(v, "volume", "header_bytes", header, 0, int64_t(1) << 40));
  double fit = 1.0;
  SLF_RETURN_IF_ERROR(f.number(v, "volume", "fit", fit, 0.0, 1e9));

  const auto voxels = checked_mul3(uint64_t(dims[0]), uint64_t(dims[1]), uint64_t(dims[2]));
  if (!voxels || *voxels > limits.max_voxels)
    return LimitExceeded("'" + f.file() + "': volume.dims: " + v["dims"].dump() + " exceeds the limit of " +
                         std::to_string(limits.max_voxels) + " voxels");
  const uint64_t payload = *voxels * uint64_t(bits / 8);
  const std::string file = resolve(base_dir, path);
  auto read = read_file(file, std::min(limits.max_raw_bytes, payload + uint64_t(header)));
  if (!read.ok()) return read.status().with_context("'" + f.file() + "': volume.path");
  const std::vector<uint8_t>& bytes = *read;
  if (!range_within(uint64_t(header), payload, bytes.size()))
    return Truncated("'" + file + "': expected " + std::to_string(payload) + " bytes of voxels after " +
                     std::to_string(header) + " header bytes, the file has " + std::to_string(bytes.size()));
  scene_detail::RawVoxelLayout layout;
  for (int k = 0; k < 3; ++k) layout.dims[k] = dims[k];
  layout.spacing = spacing;
  layout.bits = int(bits);
  layout.big_endian = endian == "big";
  layout.is_signed = is_signed;
  layout.fit = fit;
  return scene_detail::decode_raw_voxels(bytes.data() + header, layout);
}

StatusOr<std::vector<scene_detail::MeshPart>> parse_meshes(const Fields& f, const json& root,
                                                            const std::string& base_dir,
                                                            const SceneLimits& limits) {
  const json& arr = root["meshes"];
  if (!arr.is_array() || arr.empty() || arr.size() > 1024)
    return f.error("meshes", "expected an array of 1 to 1024 meshes");
  std::vector<scene_detail::MeshPart> parts;
  for (size_t i = 0; i < arr.size(); ++i) {
    const json& m = arr[i];
    const std::string where = "meshes[" + std::to_string(i) + "]";
    SLF_RETURN_IF_ERROR(f.only(m, where, {"path", "scale", "translate", "material"}));
    std::string path;
    SLF_RETURN_IF_ERROR(f.string(m, where, "path", path));
    if (path.empty()) return f.error(where + ".path", "missing");
    double scale = 1.0;
    glm::dvec3 translate(0.0);
    SLF_RETURN_IF_ERROR(f.number(m, where, "scale", scale, 1e-12, 1e12));
    SLF_RETURN_IF_ERROR(f.vec3(m, where, "translate", translate, -1e12, 1e12));
    scene_detail::MeshPart part;
    std::string texture;
    if (m.contains("material"))
      SLF_RETURN_IF_ERROR(parse_material(f, m["material"], where + ".material", part.material, &texture));
    const std::string file = resolve(base_dir, path);
    auto mesh = read_mesh(file, limits.mesh);
    if (!mesh.ok()) return mesh.status().with_context("'" + f.file() + "': " + where);
    const Mesh& me = *mesh;
    // A mesh without triangles would render black and leave the scene without bounds.
    if (me.triangles.empty()) return f.error(where, "'" + file + "' has 0 triangles (a scene mesh needs at least one)");
    for (const auto& t : me.triangles)
      for (uint32_t v : t)
        if (v >= me.positions.size())
          return FormatError("'" + file + "': a triangle refers to vertex " + std::to_string(v) + " of " +
                             std::to_string(me.positions.size()));
    part.triangles = me.triangles;
    part.positions.reserve(me.positions.size());
    for (const glm::vec3& p : me.positions) part.positions.push_back(glm::dvec3(p) * scale + translate);
    if (me.normals.size() == me.positions.size())
      for (const glm::vec3& n : me.normals) part.normals.push_back(glm::dvec3(n));
    if (me.colours.size() == me.positions.size())
      for (const auto& c : me.colours) part.colours.push_back(glm::vec4(c[0], c[1], c[2], c[3]) / 255.0f);
    if (me.texcoords.size() == me.positions.size())
      for (const glm::vec2& t : me.texcoords) part.texcoords.push_back(glm::dvec2(t));
    if (texture.empty() && !me.texture_path.empty())
      texture = (std::filesystem::path(file).parent_path() / me.texture_path).string();
    else if (!texture.empty())
      texture = resolve(base_dir, texture);
    if (!texture.empty() && !part.texcoords.empty()) {
      auto image = read_image(texture, limits.texture);
      if (!image.ok()) return image.status().with_context("'" + f.file() + "': " + where + " texture");
      if (image->width <= 0 || image->height <= 0 || image->channels < 1 || image->channels > 4)
        return FormatError("'" + texture + "': unusable texture");
      part.texture = std::move(image).value();
    }
    parts.push_back(std::move(part));
  }
  return parts;
}

}  // namespace

StatusOr<std::unique_ptr<Scene>> parse_scene(const std::string& json_text, const std::string& base_dir,
                                             const std::string& name, const SceneLimits& limits) {
  Fields f(name);
  json root;
  try {
    root = json::parse(json_text);
  } catch (const json::parse_error& e) {
    return FormatError("'" + name + "' byte " + std::to_string(e.byte) + ": invalid JSON: " + e.what());
  } catch (const std::exception& e) {
    return FormatError("'" + name + "': invalid JSON: " + e.what());
  }
  SLF_RETURN_IF_ERROR(f.only(root, "", {"name", "volume", "meshes", "transfer_function", "effects", "lighting",
                                        "material", "$schema", "comment"}));
  if (root.contains("volume") == root.contains("meshes"))
    return f.error("(top level)", "give exactly one of \"volume\" and \"meshes\"");

  auto sd = std::make_shared<SceneData>(SceneData{
      .name = "scene",
      .kind = {},
      .effects = {},
      .ambient = 0.15f,
      .lights = {},
      .volume_material = {},
      .model = scene_detail::EllipsoidModel({}, TransferFunction::PhantomDefault())});
  SLF_RETURN_IF_ERROR(f.string(root, "", "name", sd->name));
  SLF_RETURN_IF_ERROR(parse_effects(f, root, sd->effects));
  SLF_RETURN_IF_ERROR(parse_lighting(f, root, *sd));
  if (root.contains("material")) {
    if (root.contains("meshes")) return f.error("material", "for meshes, give each mesh its own material");
    SLF_RETURN_IF_ERROR(parse_material(f, root["material"], "material", sd->volume_material, nullptr));
  }

  if (root.contains("meshes")) {
    if (root.contains("transfer_function")) return f.error("transfer_function", "only volumes have one");
    SLF_ASSIGN_OR_RETURN(auto parts, parse_meshes(f, root, base_dir, limits));
    scene_detail::MeshModel model(std::move(parts));
    sd->kind = "surface (" + std::to_string(model.triangle_count()) + " triangles)";
    sd->model = std::move(model);
  } else {
    const json& v = root["volume"];
    std::string type;
    if (v.is_object()) SLF_RETURN_IF_ERROR(f.string(v, "volume", "type", type));
    SLF_ASSIGN_OR_RETURN(TransferFunction tf, parse_transfer_function(f, root));
    if (type == "phantom") {
      SLF_RETURN_IF_ERROR(f.only(v, "volume", {"type", "skin"}));
      PhantomOptions po;
      SLF_RETURN_IF_ERROR(f.boolean(v, "volume", "skin", po.skin));
      const auto e = shepp_logan_3d(po);
      sd->kind = "volume (analytic Kak-Slaney 3-D Shepp-Logan, " + std::to_string(e.size()) + " ellipsoids)";
      sd->model = scene_detail::EllipsoidModel(e, std::move(tf));
    } else if (type == "ellipsoids") {
      SLF_RETURN_IF_ERROR(f.only(v, "volume", {"type", "ellipsoids"}));
      SLF_ASSIGN_OR_RETURN(auto e, parse_ellipsoids(f, v));
      sd->kind = "volume (analytic, " + std::to_string(e.size()) + " ellipsoids)";
      sd->model = scene_detail::EllipsoidModel(e, std::move(tf));
    } else if (type == "raw") {
      double step = 0.5;
      bool skipping = true;
      SLF_RETURN_IF_ERROR(f.number(v, "volume", "step", step, 0.01, 4.0));
      SLF_RETURN_IF_ERROR(f.boolean(v, "volume", "skipping", skipping));
      SLF_ASSIGN_OR_RETURN(auto grid, read_raw_volume(f, v, base_dir, limits));
      sd->kind = "volume (raw " + std::to_string(grid.nx) + "x" + std::to_string(grid.ny) + "x" +
                 std::to_string(grid.nz) + ", trilinear)";
      sd->model = scene_detail::VoxelModel(std::move(grid), std::move(tf), step, skipping);
    } else {
      return f.error("volume.type", "expected \"phantom\", \"ellipsoids\" or \"raw\"");
    }
  }
  return std::make_unique<Scene>(std::move(sd));
}

StatusOr<std::unique_ptr<Scene>> load_scene(const std::string& path, const SceneLimits& limits) {
  SLF_ASSIGN_OR_RETURN(auto bytes, read_file(path, limits.max_json_bytes));
  const std::string text(bytes.begin(), bytes.end());
  return parse_scene(text, std::filesystem::path(path).parent_path().string(), path, limits);
}

std::string phantom_scene_json() {
  return R"({
  "name": "phantom",
  "comment": "The embedded default: Kak-Slaney 3-D Shepp-Logan head phantom with skin, inside [-1, 1]^3.",
  "volume": {"type": "phantom", "skin": true},
  "transfer_function": {
    "reference_length": 0.1,
    "points": [
      {"density": 0.0,  "colour": [0.93, 0.72, 0.60], "opacity": 0.0},
      {"density": 0.4,  "colour": [0.93, 0.72, 0.60], "opacity": 0.0},
      {"density": 0.45, "colour": [0.93, 0.72, 0.60], "opacity": 0.25},
      {"density": 0.6,  "colour": [0.93, 0.72, 0.60], "opacity": 0.25},
      {"density": 0.65, "colour": [0.93, 0.72, 0.60], "opacity": 0.0},
      {"density": 1.5,  "colour": [0.96, 0.94, 0.88], "opacity": 0.0},
      {"density": 1.6,  "colour": [0.96, 0.94, 0.88], "opacity": 1.0}
    ]
  },
  "effects": {"shading": "lambert", "shadows": false, "transparency": true, "background": false},
  "lighting": {
    "ambient": 0.15,
    "lights": [
      {"direction": [1.0, -0.5, 0.8], "colour": [1, 1, 1], "intensity": 0.85},
      {"direction": [-0.6, 0.8, -0.2], "colour": [1, 1, 1], "intensity": 0.25}
    ]
  }
}
)";
}

std::unique_ptr<Scene> make_phantom_scene(const PhantomOptions& options) {
  std::string text = phantom_scene_json();
  if (!options.skin) text.replace(text.find("\"skin\": true"), 12, "\"skin\": false");
  auto scene = parse_scene(text, "", "embedded phantom");
  assert(scene.ok());
  return std::move(scene).value();
}

}  // namespace slf
