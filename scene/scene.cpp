// The tracing pipeline: one template instantiation per (model, shading, shadows,
// transparency, background), chosen once per call from the plan.
#include "scene/scene.h"

#include <cmath>
#include <sstream>

#include "scene/detail/scene_data.h"

namespace slf {

const char* shading_model_name(ShadingModel model) {
  switch (model) {
    case ShadingModel::kEmissive: return "emissive";
    case ShadingModel::kLambert: return "lambert";
    case ShadingModel::kPhong: return "phong";
  }
  return "?";
}

std::string RenderPlan::to_string() const {
  std::string s = shading_model_name(shading);
  if (shadows) s += "+shadows";
  if (transparency) s += "+transparency";
  if (background) s += "+background";
  return s;
}

namespace scene_detail {

std::vector<Light> default_lights() {
  // Key light from the front-right and above for the default camera (azimuth 0 looks from
  // +x), and a weak fill from the other side so nothing facing away is pitch black.
  return {{glm::normalize(glm::dvec3(1.0, -0.5, 0.8)), glm::vec3(0.85f)},
          {glm::normalize(glm::dvec3(-0.6, 0.8, -0.2)), glm::vec3(0.25f)}};
}

namespace {

// Stop compositing once less than this much light can still come through: the colour
// error it causes is below half an 8-bit step.
constexpr double kTerminate = 1.0 / 512.0;

template <ShadingModel S, bool kShadows, bool kTransp, class Model>
glm::vec3 shade(const SceneData& sd, const Model& model, const Segment& seg, const glm::dvec3& dir) {
  if constexpr (S == ShadingModel::kEmissive) {
    (void)sd, (void)model, (void)dir;
    return seg.colour;
  } else {
    const SurfaceMaterial& mat = seg.material ? *seg.material : sd.volume_material;
    glm::vec3 diffuse(sd.ambient), specular(0.0f);
    for (const Light& light : sd.lights) {
      const double ndl = glm::dot(seg.normal, light.to_light);
      if (!(ndl > 0.0)) continue;
      double visible = 1.0;
      if constexpr (kShadows) {
        visible = model.template transmittance<kTransp>(seg.shadow_origin, light.to_light);
        if (!(visible > 0.0)) continue;
      }
      diffuse += light.radiance * float(ndl * visible);
      if constexpr (S == ShadingModel::kPhong) {
        // Phong: mirror the light about the normal, compare with the way to the viewer.
        const glm::dvec3 reflected = 2.0 * ndl * seg.normal - light.to_light;
        const double rv = -glm::dot(reflected, dir);
        if (rv > 0.0)
          specular += light.radiance * float(mat.specular * std::pow(rv, double(mat.shininess)) * visible);
      }
    }
    if constexpr (S == ShadingModel::kPhong) return seg.colour * diffuse + specular;
    return seg.colour * diffuse;
  }
}

template <class Model, ShadingModel S, bool kShadows, bool kTransp, bool kBg>
void trace(const SceneData& sd, std::span<const Ray> rays, std::span<RaySample> out) {
  const Model& model = std::get<Model>(sd.model);
  const glm::vec3 bg = sd.effects.background_colour;
  for (size_t i = 0; i < rays.size(); ++i) {
    const Ray& ray = rays[i];
    RaySample& s = out[i];
    s = RaySample{};
    double t0, t1;
    glm::dvec3 colour(0.0);
    double through = 1.0;
    const bool finite_ray = std::isfinite(ray.origin.x + ray.origin.y + ray.origin.z) &&
                            std::isfinite(ray.direction.x + ray.direction.y + ray.direction.z) &&
                            glm::dot(ray.direction, ray.direction) > 0.0;
    const bool hit = finite_ray && model.entry(ray, t0, t1);
    if (hit) {
      Ray r{ray.origin, glm::normalize(ray.direction)};
      constexpr bool kNormals = S != ShadingModel::kEmissive;
      model.template march<kTransp, kNormals>(r, t0, t1, [&](const Segment& seg) {
        const glm::vec3 c = shade<S, kShadows, kTransp>(sd, model, seg, r.direction);
        colour += through * seg.alpha * glm::dvec3(c);
        through *= 1.0 - seg.alpha;
        return through > kTerminate;
      });
    }
    if constexpr (kBg) {
      colour += through * glm::dvec3(bg);
      s.a = 1.0f;
      s.covered = true;
    } else {
      s.a = float(1.0 - through);
      s.covered = hit;
    }
    s.r = float(std::clamp(colour.r, 0.0, 1.0));
    s.g = float(std::clamp(colour.g, 0.0, 1.0));
    s.b = float(std::clamp(colour.b, 0.0, 1.0));
    s.source = s.covered ? 0 : -1;
  }
}

using TraceFn = void (*)(const SceneData&, std::span<const Ray>, std::span<RaySample>);

template <class Model, ShadingModel S, bool kShadows, bool kTransp>
TraceFn pick_bg(bool bg) {
  return bg ? &trace<Model, S, kShadows, kTransp, true> : &trace<Model, S, kShadows, kTransp, false>;
}
template <class Model, ShadingModel S, bool kShadows>
TraceFn pick_transp(const RenderPlan& p) {
  return p.transparency ? pick_bg<Model, S, kShadows, true>(p.background)
                        : pick_bg<Model, S, kShadows, false>(p.background);
}
template <class Model, ShadingModel S>
TraceFn pick_shadows(const RenderPlan& p) {
  return p.shadows ? pick_transp<Model, S, true>(p) : pick_transp<Model, S, false>(p);
}
template <class Model>
TraceFn pick(const RenderPlan& p) {
  switch (p.shading) {
    case ShadingModel::kEmissive: return pick_shadows<Model, ShadingModel::kEmissive>(p);
    case ShadingModel::kLambert: return pick_shadows<Model, ShadingModel::kLambert>(p);
    case ShadingModel::kPhong: return pick_shadows<Model, ShadingModel::kPhong>(p);
  }
  return pick_shadows<Model, ShadingModel::kLambert>(p);
}

}  // namespace
}  // namespace scene_detail

Scene::Scene(std::shared_ptr<const scene_detail::SceneData> data) : data_(std::move(data)) {}
Scene::~Scene() = default;

void Scene::sample(std::span<const Ray> rays, std::span<RaySample> out) const {
  sample_with_plan(plan(), rays, out);
}

void Scene::sample_with_plan(const RenderPlan& plan, std::span<const Ray> rays,
                             std::span<RaySample> out) const {
  using namespace scene_detail;
  const size_t n = std::min(rays.size(), out.size());
  const TraceFn fn = std::visit(
      [&](const auto& model) { return pick<std::decay_t<decltype(model)>>(plan); }, data_->model);
  fn(*data_, rays.first(n), out.first(n));
}

std::vector<std::string> Scene::part_names() const { return {data_->name}; }

bool Scene::bounds(glm::dvec3& lo, glm::dvec3& hi) const {
  std::visit([&](const auto& model) { lo = model.lo(); hi = model.hi(); }, data_->model);
  return true;
}

const EffectSet& Scene::effects() const { return data_->effects; }
const std::string& Scene::name() const { return data_->name; }

bool Scene::is_surface() const { return data_->kind.rfind("surface", 0) == 0; }

std::string Scene::describe() const {
  std::ostringstream s;
  glm::dvec3 lo, hi;
  bounds(lo, hi);
  s << data_->name << ": " << data_->kind << "; bounds [" << lo.x << ", " << hi.x << "] x [" << lo.y
    << ", " << hi.y << "] x [" << lo.z << ", " << hi.z << "]; effects " << plan().to_string();
  return s.str();
}

void StraightAlphaSource::sample(std::span<const Ray> rays, std::span<RaySample> out) const {
  source_.sample(rays, out);
  for (size_t i = 0; i < std::min(rays.size(), out.size()); ++i) {
    RaySample& s = out[i];
    if (!s.covered || !(s.a > 0.0f)) {
      s.r = s.g = s.b = s.a = 0.0f;
      continue;
    }
    // Lights that add up to more than 1 can put a channel above alpha: clamp as Scene does.
    s.r = std::min(1.0f, s.r / s.a);
    s.g = std::min(1.0f, s.g / s.a);
    s.b = std::min(1.0f, s.b / s.a);
  }
}

}  // namespace slf
