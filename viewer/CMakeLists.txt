# slf_viewer: object-space OpenGL rendering of spherical light fields (spec/viewer.md).
# OSMesa only: libGL (glvnd) must never be linked into the same binary.
find_package(ZLIB REQUIRED)  # APNG frames (animated_png.cpp); zlib1g-dev comes with libpng-dev
add_library(slf_viewer STATIC
  animated_png.cpp
  osmesa_backend.cpp
  field_renderer.cpp
  gpu_decoder.cpp
  depth_corrected_view.cpp
  gpu_depth_corrected.cpp
  function_colour_source.cpp
  shaded_mesh.cpp
  hybrid_view.cpp
  loaded_field.cpp
  output_image.cpp
  reader_colour_source.cpp
  view_camera.cpp)
target_link_libraries(slf_viewer PUBLIC slf_rays slf slf_geometry slf_mesh slf_image slf_core glm::glm
                      PRIVATE slf_container PkgConfig::OSMESA ZLIB::ZLIB)
slf_target_defaults(slf_viewer)
add_subdirectory(window)
