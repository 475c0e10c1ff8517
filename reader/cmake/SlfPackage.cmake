# Install rules for the reader (component slf_reader): libslf.so, the C and C++ headers, the
# CMake package and slf.pc.
include(CMakePackageConfigHelpers)
set(SLF_PACKAGE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/slf)

install(TARGETS slf_shared EXPORT slfTargets COMPONENT slf_reader
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
# The public headers, each including only the others: nothing of format/ and neither
# slf/advanced.h nor slf/lod.h (unit-level calls for this project's tools).
install(FILES ${CMAKE_CURRENT_SOURCE_DIR}/include/slf.h DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}
        COMPONENT slf_reader)
install(FILES ${CMAKE_CURRENT_SOURCE_DIR}/include/slf/field.h ${CMAKE_CURRENT_SOURCE_DIR}/include/slf/mesh_intersector.h
              ${PROJECT_SOURCE_DIR}/include/slf/export.h ${PROJECT_SOURCE_DIR}/include/slf/limits.h
              ${PROJECT_SOURCE_DIR}/include/slf/status.h ${PROJECT_SOURCE_DIR}/include/slf/types.h
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/slf COMPONENT slf_reader)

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
