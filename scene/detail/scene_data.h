// Internal: what a built scene holds.
#pragma once

#include <string>
#include <variant>
#include <vector>

#include "scene/detail/models.h"
#include "scene/effects.h"

namespace slf::scene_detail {

struct Light {
  glm::dvec3 to_light{0.0, 0.0, 1.0};  // unit, towards the light
  glm::vec3 radiance{1.0f};            // colour * intensity
};

struct SceneData {
  std::string name = "scene";
  std::string kind;  // for describe()
  EffectSet effects;
  float ambient = 0.15f;
  std::vector<Light> lights;
  SurfaceMaterial volume_material;  // specular weight and shininess of volume samples
  std::variant<EllipsoidModel, VoxelModel, MeshModel> model;
};

// The default lights and transfer function of the phantom scene, shared with the parser.
std::vector<Light> default_lights();

}  // namespace slf::scene_detail
