// The optional effects a scene names, and the plan the renderer compiles from them.
// A plan selects one template instantiation of the tracing pipeline: an effect that is
// off contributes no code and no per-sample test to the loop that runs.
#pragma once

#include <string>

#include <glm/vec3.hpp>

namespace slf {

enum class ShadingModel { kEmissive, kLambert, kPhong };

const char* shading_model_name(ShadingModel model);

// What a scene asks for (scene JSON "effects").
struct EffectSet {
  ShadingModel shading = ShadingModel::kLambert;
  bool shadows = false;       // occlusion of directional lights
  bool transparency = false;  // partial opacity: volumes composite, surfaces let rays through
  bool background = false;    // every ray is covered; misses show background_colour
  glm::vec3 background_colour{0.0f};
};

// Which pipeline runs. Built from an EffectSet; tests and benchmarks may switch an effect
// on that the scene does not ask for, to show it changes nothing when its inputs are neutral.
struct RenderPlan {
  ShadingModel shading = ShadingModel::kLambert;
  bool shadows = false;
  bool transparency = false;
  bool background = false;

  static RenderPlan from(const EffectSet& e) {
    return {e.shading, e.shadows, e.transparency, e.background};
  }
  std::string to_string() const;
};

}  // namespace slf
