if(TARGET zstd::libzstd_shared)
  set(SLF_TEST_ZSTD zstd::libzstd_shared)
else()
  set(SLF_TEST_ZSTD ${SLF_ZSTD})
endif()
slf_add_gtest(test_reader SOURCES reader_test.cpp LIBS slf slf_container ${SLF_TEST_ZSTD})

# The C API from C: a sample field, the example program compiled as C against the in-tree
# library, and the same program against the installed package (CMake config and pkg-config).
add_executable(slf_make_sample_field make_sample_field.cpp)
target_link_libraries(slf_make_sample_field PRIVATE slf_container)
slf_target_defaults(slf_make_sample_field)
add_executable(c_api_example c_api_example.c)
target_link_libraries(c_api_example PRIVATE slf_shared)
target_compile_options(c_api_example PRIVATE -Wall -Wextra -Wpedantic)
set_target_properties(c_api_example PROPERTIES C_STANDARD 11 C_EXTENSIONS OFF)

set(SLF_SAMPLE_FIELD ${CMAKE_CURRENT_BINARY_DIR}/sample.slf)
add_test(NAME reader.make_sample_field COMMAND slf_make_sample_field ${SLF_SAMPLE_FIELD})
set_tests_properties(reader.make_sample_field PROPERTIES FIXTURES_SETUP slf_sample LABELS reader)
add_test(NAME reader.c_api_example COMMAND c_api_example ${SLF_SAMPLE_FIELD})
set_tests_properties(reader.c_api_example PROPERTIES FIXTURES_REQUIRED slf_sample LABELS reader)
# Many threads, each with its own cursor, on one field through the C++ and the C API; the
# tsan preset builds and runs only this and the sample field (scripts/test.sh).
add_executable(reader_concurrency_stress concurrency_stress.cpp)
target_link_libraries(reader_concurrency_stress PRIVATE slf Threads::Threads)
slf_target_defaults(reader_concurrency_stress)
add_test(NAME reader.concurrency_stress COMMAND reader_concurrency_stress ${SLF_SAMPLE_FIELD})
set_tests_properties(reader.concurrency_stress PROPERTIES FIXTURES_REQUIRED slf_sample LABELS reader TIMEOUT 120)
# libslf.so and libslf_validate.so export their C API and (libslf) the public C++ API only.
add_test(NAME reader.exported_symbols
         COMMAND ${CMAKE_COMMAND} -DNM=${CMAKE_NM} -DLIBSLF=$<TARGET_FILE:slf_shared>
                 -DLIBVALIDATE=$<TARGET_FILE:slf_validate_shared>
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/exported_symbols.cmake)
set_tests_properties(reader.exported_symbols PROPERTIES LABELS reader)
# Debian's python3 (numpy) runs the README's Python program; tests/python finds the same one.
find_program(SLF_SYSTEM_PYTHON3 python3 PATHS /usr/bin NO_DEFAULT_PATH)
add_test(NAME reader.install_consumer
         COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${PROJECT_BINARY_DIR} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
                 -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/install-test -DSAMPLE=${SLF_SAMPLE_FIELD}
                 -DC_COMPILER=${CMAKE_C_COMPILER} -DPYTHON=${SLF_SYSTEM_PYTHON3}
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/install_test.cmake)
# Needs libslf.so built (it is part of `all`); a consumer build takes a few seconds.
set_tests_properties(reader.install_consumer PROPERTIES FIXTURES_REQUIRED slf_sample LABELS "reader;no-asan"
                     TIMEOUT 300)

# The conformance vectors of spec/vectors/ (README there): the generator that made them, a
# check that it still makes exactly the committed bytes, and the reader read against them.
add_executable(slf_make_test_vectors make_test_vectors.cpp)
target_link_libraries(slf_make_test_vectors PRIVATE slf slf_container nlohmann_json::nlohmann_json)
slf_target_defaults(slf_make_test_vectors)
add_test(NAME reader.test_vectors_reproduce
         COMMAND slf_make_test_vectors --check ${PROJECT_SOURCE_DIR}/spec/vectors)
set_tests_properties(reader.test_vectors_reproduce PROPERTIES LABELS reader)
slf_add_gtest(test_reader_vectors SOURCES vectors_test.cpp LIBS slf slf_container nlohmann_json::nlohmann_json)
# ... and `slf validate` finds every vector valid (exit 0).
file(GLOB SLF_TEST_VECTORS ${PROJECT_SOURCE_DIR}/spec/vectors/*.slf)
add_test(NAME reader.test_vectors_validate COMMAND slf_tool validate ${SLF_TEST_VECTORS})
set_tests_properties(reader.test_vectors_validate PROPERTIES LABELS reader)
