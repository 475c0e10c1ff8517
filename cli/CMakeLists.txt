# The `slf` tool: one executable; every cmd_*.cpp registers one subcommand.
file(GLOB SLF_CLI_COMMANDS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cmd_*.cpp)
add_executable(slf_tool main.cpp ${SLF_CLI_COMMANDS})
set_target_properties(slf_tool PROPERTIES OUTPUT_NAME slf RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
target_link_libraries(slf_tool PRIVATE CLI11::CLI11 nlohmann_json::nlohmann_json slf_core)
foreach(lib slf_rays slf_geometry slf_codec slf_image slf_mesh slf_container slf slf_converters slf_scene slf_validator slf_viewer
            slf_bench_sources)
  if(TARGET ${lib})
    target_link_libraries(slf_tool PRIVATE ${lib})
  endif()
endforeach()
slf_target_defaults(slf_tool)
install(TARGETS slf_tool RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
