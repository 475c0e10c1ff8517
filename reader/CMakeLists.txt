# The reader library (spec/slf.md): C++ API slf/field.h and C API slf.h (installed), and the
# opt-in unit-level calls of slf/advanced.h and slf/lod.h (this project's tools only).
#   slf        STATIC, used inside this project (alias slf::slf), like every other slf_* layer;
#              its public links are the format/ layers advanced.h and lod.h include.
#   slf_shared SHARED libslf.so, what `cmake --install` ships: find_package(slf) -> slf::slf,
#              pkg-config slf. Same objects; its static dependencies are linked in privately,
#              and it exports only the slf_* C API and the SLF_API-marked slf:: C++ API
#              (hidden visibility by default, libslf.map for the static dependencies).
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
target_link_options(slf_shared PRIVATE -Wl,--version-script=${CMAKE_CURRENT_SOURCE_DIR}/libslf.map)
set_property(TARGET slf_shared APPEND PROPERTY LINK_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/libslf.map)
# The installed headers only: reader/include/slf (field.h, mesh_intersector.h), include/slf.
target_include_directories(slf_shared PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_compile_features(slf_shared PUBLIC cxx_std_20)

include(cmake/SlfPackage.cmake)
