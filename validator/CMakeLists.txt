# slf_validator: an independent byte-level checker of spec/slf.md (its own read path: it does
# not use the reader or the container parser). Issue codes: spec/validator.md.
add_library(slf_validator STATIC validator.cpp issues.cpp decode.cpp report.cpp)
target_link_libraries(slf_validator PUBLIC slf_core PRIVATE slf_geometry slf_mesh ${SLF_ZSTD}
                      nlohmann_json::nlohmann_json)
slf_target_defaults(slf_validator)

# libslf_validate.so: the C API over it (include/slf_validate.h), for bindings such as the
# Python package's slf.validate. Shipped with the reader (component slf_reader).
add_library(slf_validate_shared SHARED c_api.cpp)
set_target_properties(slf_validate_shared PROPERTIES OUTPUT_NAME slf_validate
  VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}
  LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/lib)
target_include_directories(slf_validate_shared PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(slf_validate_shared PRIVATE slf_validator)
# Only the C API (SLF_API in slf_validate.h) is exported: the static libraries inside (zstd,
# draco) stay private, and so do the C++ standard library's instantiations (libslf_validate.map).
target_link_options(slf_validate_shared PRIVATE -Wl,--exclude-libs,ALL
                    -Wl,--version-script=${CMAKE_CURRENT_SOURCE_DIR}/libslf_validate.map)
set_property(TARGET slf_validate_shared APPEND PROPERTY LINK_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/libslf_validate.map)
slf_target_defaults(slf_validate_shared)
install(TARGETS slf_validate_shared COMPONENT slf_reader LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(FILES include/slf_validate.h DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} COMPONENT slf_reader)
