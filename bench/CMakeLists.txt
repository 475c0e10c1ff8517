# One Google Benchmark executable per bench_*.cpp; each compares against a baseline in the
# same run. Each is run on its own (build/release/bench/bench_NAME); spec/bench.md says what each measures.
file(GLOB SLF_BENCHES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_*.cpp)
foreach(src ${SLF_BENCHES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE benchmark::benchmark slf_core)
  foreach(lib slf_rays slf_geometry slf_codec slf_image slf_mesh slf_container slf slf_converters slf_scene slf_validator slf_viewer)
    if(TARGET ${lib})
      target_link_libraries(${name} PRIVATE ${lib})
    endif()
  endforeach()
  slf_target_defaults(${name})
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bench)
endforeach()
# The depth benchmark builds its cube with the converter tests' synthetic slabs.
target_sources(bench_depth PRIVATE ${PROJECT_SOURCE_DIR}/tests/converters/test_util.cpp)
# The conversion benchmark builds its default cube the same way.
target_sources(bench_convert PRIVATE ${PROJECT_SOURCE_DIR}/tests/converters/test_util.cpp)
