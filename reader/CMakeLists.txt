# The reader library (spec/slf.md): C++ API slf/field.h and C API slf.h.
#   slf        STATIC, used inside this project (alias slf::slf), like every other slf_* layer.
#   slf_shared SHARED libslf.so, what `cmake --install` ships: find_package(slf) -> slf::slf,
#              pkg-config slf. Same objects; its static dependencies are linked in privately.
add_library(slf_reader_objects OBJECT src/field.cpp src/lod.cpp src/mesh_intersector.cpp src/triangle_locator.cpp src/c_api.cpp)
target_include_directories(slf_reader_objects PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_link_libraries(slf_reader_objects PUBLIC slf_container slf_codec slf_geometry slf_mesh slf_core glm::glm)
slf_target_defaults(slf_reader_objects)

# Linking the object library puts its objects into each library that links it directly.
add_library(slf STATIC)
target_link_libraries(slf PUBLIC slf_reader_objects)
add_library(slf::slf ALIAS slf)

add_library(slf_shared SHARED)
set_target_properties(slf_shared PROPERTIES OUTPUT_NAME slf EXPORT_NAME slf
  VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}
  LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/lib)
target_link_libraries(slf_shared PRIVATE slf_reader_objects PUBLIC glm::glm)
target_include_directories(slf_shared PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/slf>)
target_compile_features(slf_shared PUBLIC cxx_std_20)

include(cmake/SlfPackage.cmake)
