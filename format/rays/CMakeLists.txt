# slf_rays: the vocabulary that sources, scenes and views share, header-only over GLM: a
# viewing ray, a radiance sample and the RadianceSource that answers rays (converters, scene,
# viewer), and the one camera model (scene renderer and viewer).
add_library(slf_rays INTERFACE)
target_include_directories(slf_rays INTERFACE $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_link_libraries(slf_rays INTERFACE glm::glm)
