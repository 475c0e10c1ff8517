# The validator's crafted corpus (one ctest per issue code), byte-flip and limit tests.
add_library(slf_validator_corpus STATIC corpus.cpp)
target_link_libraries(slf_validator_corpus PUBLIC slf_validator slf_container slf_codec slf_core
                      PRIVATE ${SLF_ZSTD})
slf_target_defaults(slf_validator_corpus)

slf_add_gtest(validator_test SOURCES validator_test.cpp
              LIBS slf_validator_corpus slf_validator nlohmann_json::nlohmann_json)
slf_add_gtest(validator_limits_test SOURCES limits_test.cpp
              LIBS slf_validator_corpus slf_validator $<$<TARGET_EXISTS:slf>:slf> ${SLF_ZSTD})
if(TARGET slf)
  target_compile_definitions(validator_limits_test PRIVATE SLF_HAVE_READER=1)
endif()

# Writes the corpus as files: make_validator_corpus <dir> (also the validator fuzzer's seeds).
add_executable(make_validator_corpus make_corpus_main.cpp)
target_link_libraries(make_validator_corpus PRIVATE slf_validator_corpus)
slf_target_defaults(make_validator_corpus)

if(TARGET slf_tool)
  add_test(NAME validator_cli_exit_status
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli_exit_test.sh $<TARGET_FILE:slf_tool>
                   $<TARGET_FILE:make_validator_corpus>
           WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(validator_cli_exit_status PROPERTIES LABELS validator)
  add_test(NAME cli_info_proxy
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli_info_proxy_test.sh $<TARGET_FILE:slf_tool>
                   $<TARGET_FILE:make_validator_corpus>
           WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(cli_info_proxy PROPERTIES LABELS "validator;cli")
endif()

if(TARGET slf)
  slf_add_gtest(framed_units_test SOURCES framed_units_test.cpp LIBS slf_validator_corpus slf_validator slf)
endif()

slf_add_gtest(validator_threads_test SOURCES threads_test.cpp LIBS slf_validator_corpus slf_validator ${SLF_ZSTD})
