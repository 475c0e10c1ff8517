# Install rules for the reader (component slf_reader): libslf.so, the C and C++ headers (the
# C++ API's own includes from format/ go under include/slf/), the CMake package and slf.pc.
include(CMakePackageConfigHelpers)
set(SLF_PACKAGE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/slf)

install(TARGETS slf_shared EXPORT slfTargets COMPONENT slf_reader
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(FILES ${CMAKE_CURRENT_SOURCE_DIR}/include/slf.h DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}
        COMPONENT slf_reader)
install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/include/slf DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}
        COMPONENT slf_reader FILES_MATCHING PATTERN "*.h")
foreach(header format/core/status.h format/codec/unit_codec.h format/container/field_description.h
               format/container/mesh_chunk.h format/container/proxy.h
               format/geometry/directional_sphere.h format/geometry/positional_sphere.h)
  get_filename_component(dir ${header} DIRECTORY)
  install(FILES ${PROJECT_SOURCE_DIR}/${header} DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/slf/${dir}
          COMPONENT slf_reader)
endforeach()

install(EXPORT slfTargets NAMESPACE slf:: DESTINATION ${SLF_PACKAGE_DIR} COMPONENT slf_reader)
configure_package_config_file(${CMAKE_CURRENT_SOURCE_DIR}/cmake/slfConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/slfConfig.cmake INSTALL_DESTINATION ${SLF_PACKAGE_DIR})
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/slfConfigVersion.cmake
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMajorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/slfConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/slfConfigVersion.cmake
        DESTINATION ${SLF_PACKAGE_DIR} COMPONENT slf_reader)

configure_file(${CMAKE_CURRENT_SOURCE_DIR}/slf.pc.in ${CMAKE_CURRENT_BINARY_DIR}/slf.pc @ONLY)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/slf.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig
        COMPONENT slf_reader)
