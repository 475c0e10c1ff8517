# slf_add_gtest(<name> SOURCES <files...> LIBS <targets...>): one GoogleTest binary,
# its tests registered with ctest one by one (label = the folder it lives in).
function(slf_add_gtest name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest_main)
  slf_target_defaults(${name})
  get_filename_component(area ${CMAKE_CURRENT_SOURCE_DIR} NAME)
  gtest_discover_tests(${name} PROPERTIES LABELS ${area}
                       WORKING_DIRECTORY ${PROJECT_SOURCE_DIR} DISCOVERY_TIMEOUT 60)
endfunction()

set(SLF_TEST_DATA_DIR ${CMAKE_CURRENT_SOURCE_DIR}/data)

foreach(area core geometry codec image mesh container reader converters scene validator viewer cli bench python)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${area}/CMakeLists.txt)
    add_subdirectory(${area})
  endif()
endforeach()
# The fuzz targets' replay form (their libFuzzer form is the `fuzz` preset's).
if(NOT SLF_BUILD_FUZZERS)
  add_subdirectory(fuzz)
endif()
