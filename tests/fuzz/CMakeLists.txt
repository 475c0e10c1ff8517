# The fuzz targets ("name:library[,library...]"), in two forms:
#  - with SLF_BUILD_FUZZERS (the `fuzz` preset: clang-14): libFuzzer executables, the slf
#    libraries instrumented for coverage with ASan + UBSan; scripts/fuzz.sh runs them.
#  - otherwise (from tests/): replay_<target>, the same target over its seeds and every input
#    a fuzzer once failed on (corpus/<name>/, regressions/<name>/), registered with ctest, so
#    each configuration (release, asan) keeps those inputs passing.
set(SLF_FUZZ_TARGETS
    "geometry:slf_geometry" "codec:slf_codec" "validator:slf_validator,slf" "reader:slf"
    "lid:slf_converters" "lif:slf_converters" "scene:slf_scene" "shard:slf_container")

if(SLF_BUILD_FUZZERS)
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
endif()

foreach(entry ${SLF_FUZZ_TARGETS})
  string(REPLACE ":" ";" parts ${entry})
  list(GET parts 0 name)
  list(GET parts 1 libs)
  string(REPLACE "," ";" libs ${libs})
  set(missing FALSE)
  foreach(lib ${libs})
    if(NOT TARGET ${lib})
      set(missing TRUE)
    endif()
  endforeach()
  if(missing)
    continue()
  endif()
  if(SLF_BUILD_FUZZERS)
    add_executable(fuzz_${name} fuzz_${name}.cpp)
    target_link_libraries(fuzz_${name} PRIVATE ${libs})
    target_compile_options(fuzz_${name} PRIVATE -fsanitize=fuzzer,address,undefined
                           -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
    target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer,address,undefined)
    set_target_properties(fuzz_${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/fuzz)
    slf_target_defaults(fuzz_${name})
  else()
    add_executable(replay_${name} fuzz_${name}.cpp replay_main.cpp)
    target_link_libraries(replay_${name} PRIVATE ${libs})
    slf_target_defaults(replay_${name})
    set(inputs ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name})
    if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${name})
      list(APPEND inputs ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${name})
    endif()
    add_test(NAME fuzz_replay.${name} COMMAND replay_${name} ${inputs})
    set_tests_properties(fuzz_replay.${name} PROPERTIES LABELS fuzz)
  endif()
endforeach()
