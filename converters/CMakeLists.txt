# slf_converters: light slabs, lumigraph cubes and camera grids -> spherical light fields,
# and back out. See spec/converters.md.
add_library(slf_converters STATIC
  text_tokens.cpp
  lightpack.cpp
  slab_geometry.cpp
  slab_source.cpp
  lif.cpp
  inputs.cpp
  exporters.cpp
  field_builder.cpp
  depth/camera_rig.cpp
  depth/visual_hull.cpp
  depth/depth_source.cpp
  depth/volume_fit.cpp
  depth/proxy_refine.cpp
  depth/conversion.cpp
  depth/depth_maps.cpp
)
target_link_libraries(slf_converters PUBLIC slf_rays slf_core slf_image slf_codec slf_geometry slf_container slf_mesh slf glm::glm PRIVATE nlohmann_json::nlohmann_json)
slf_target_defaults(slf_converters)
