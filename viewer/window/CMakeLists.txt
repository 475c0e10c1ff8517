# slf-viewer: the interactive window (spec/viewer.md section 12). Built only where GLFW and X11
# are installed (scripts/install-deps.sh installs libglfw3-dev and libx11-dev). It links
# libOSMesa (through slf_viewer) and never libGL: its GLFW window has no GL context.
find_package(glfw3 3.3 CONFIG QUIET)
find_package(X11 QUIET)
if(TARGET glfw AND X11_FOUND)
  add_executable(slf_window_viewer slf_viewer_main.cpp)
  set_target_properties(slf_window_viewer PROPERTIES OUTPUT_NAME slf-viewer
                        RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
  target_link_libraries(slf_window_viewer PRIVATE slf_viewer slf_rays slf_mesh CLI11::CLI11 glfw X11::X11)
  slf_target_defaults(slf_window_viewer)
else()
  message(STATUS "slf-viewer (window) not built: GLFW 3.3 (libglfw3-dev) or X11 (libx11-dev) not found")
endif()
