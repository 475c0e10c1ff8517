# slf_scene: ray-cast scenes (volumes, meshes), ground-truth images, slabs and cubes.
# See spec/scene.md.
add_library(slf_scene STATIC
  builtin.cpp
  detail/models.cpp
  phantom.cpp
  render.cpp
  scene.cpp
  scene_json.cpp
  surface.cpp
  transfer_function.cpp)
# slf_converters: the .lid text is written by its format_lid, the one its parser reads.
target_link_libraries(slf_scene PUBLIC slf_rays slf_core slf_geometry slf_image slf_mesh glm::glm
                      PRIVATE slf_converters nlohmann_json::nlohmann_json)
slf_target_defaults(slf_scene)
