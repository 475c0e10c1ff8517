# libFuzzer targets (configure with the `fuzz` preset: clang-14, SLF_BUILD_FUZZERS=ON).
# The slf libraries get coverage instrumentation and ASan+UBSan here; each target links
# -fsanitize=fuzzer. scripts/fuzz.sh runs them with the seeds in corpus/<target>/.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "SLF_BUILD_FUZZERS needs clang (cmake --preset fuzz)")
endif()

set(SLF_FUZZ_FLAGS -fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined
                   -fno-omit-frame-pointer)
foreach(lib slf_core slf_geometry slf_codec slf_image slf_mesh slf_container slf_reader_objects slf
            slf_converters slf_scene slf_validator)
  if(TARGET ${lib})
    get_target_property(kind ${lib} TYPE)
    if(NOT kind STREQUAL "INTERFACE_LIBRARY")
      target_compile_options(${lib} PRIVATE ${SLF_FUZZ_FLAGS})
    endif()
  endif()
endforeach()

function(slf_add_fuzzer name)
  cmake_parse_arguments(ARG "" "" "LIBS" ${ARGN})
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE ${ARG_LIBS})
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined
                         -fno-omit-frame-pointer)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/fuzz)
  slf_target_defaults(${name})
endfunction()

slf_add_fuzzer(fuzz_validator LIBS slf_validator)
if(TARGET slf)
  slf_add_fuzzer(fuzz_reader LIBS slf)
endif()
if(TARGET slf_converters)
  slf_add_fuzzer(fuzz_lid LIBS slf_converters)
  slf_add_fuzzer(fuzz_lif LIBS slf_converters)
endif()
if(TARGET slf_scene)
  slf_add_fuzzer(fuzz_scene LIBS slf_scene)
endif()
