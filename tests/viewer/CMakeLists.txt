find_package(ZLIB REQUIRED)  # animation_test parses the APNG chunks itself
slf_add_gtest(viewer_test
  SOURCES animation_test.cpp backend_test.cpp gpu_decode_test.cpp gpu_depth_correct_test.cpp depth_correct_test.cpp field_renderer_test.cpp image_test.cpp lod_test.cpp reader_test.cpp
  LIBS slf_viewer slf_image slf_converters slf_scene ZLIB::ZLIB)

# `slf view` end to end on the synthetic field: a turntable and an image.
if(TARGET slf_tool)
  add_test(NAME viewer.cli_demo_turntable
           COMMAND slf_tool view --demo --size 48x32 --turntable 4 --filter linear
                   -o ${CMAKE_CURRENT_BINARY_DIR}/cli_demo.png
           WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(viewer.cli_demo_turntable PROPERTIES LABELS viewer
                       PASS_REGULAR_EXPRESSION "steady state:")
  add_test(NAME viewer.cli_rejects_eye_inside
           COMMAND slf_tool view --demo --distance 0.5 -o ${CMAKE_CURRENT_BINARY_DIR}/never.png
           WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(viewer.cli_rejects_eye_inside PROPERTIES LABELS viewer WILL_FAIL TRUE)
endif()
if(TARGET slf_tool)
  # Hybrid: a floor mesh below the field (read through format/mesh), written as EXR.
  add_test(NAME viewer.cli_demo_hybrid_floor
           COMMAND slf_tool view --demo --size 48x48 --mesh tests/data/viewer/floor.obj
                   --mesh-transform 1,0,0,-1.2 -o ${CMAKE_CURRENT_BINARY_DIR}/cli_hybrid.exr
           WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(viewer.cli_demo_hybrid_floor PROPERTIES LABELS viewer)
endif()
if(TARGET slf_tool)
  # A turntable written as one animated PNG (animation_test parses such files frame by frame).
  add_test(NAME viewer.cli_demo_animation
           COMMAND slf_tool view --demo --size 40x30 --turntable 3 --fps 12
                   --animation ${CMAKE_CURRENT_BINARY_DIR}/cli_turntable.png
           WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(viewer.cli_demo_animation PROPERTIES LABELS viewer
                       PASS_REGULAR_EXPRESSION "animation: .*cli_turntable.png \\(APNG, 3 frames at 12 frames/s")
  add_test(NAME viewer.cli_lod_needs_a_file
           COMMAND slf_tool view --demo --lod 1 -o ${CMAKE_CURRENT_BINARY_DIR}/never_lod.png
           WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(viewer.cli_lod_needs_a_file PROPERTIES LABELS viewer WILL_FAIL TRUE)
endif()
if(TARGET slf_tool)
  add_test(NAME viewer.cli_gpu_decode_needs_a_file
           COMMAND slf_tool view --demo --gpu-decode -o ${CMAKE_CURRENT_BINARY_DIR}/never_gpu.png
           WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(viewer.cli_gpu_decode_needs_a_file PROPERTIES LABELS viewer WILL_FAIL TRUE)
endif()
if(TARGET slf_tool)
  # The window viewer under Xvfb (skipped, with the reason, where Xvfb or GLFW are missing).
  if(TARGET slf_window_viewer)
    set(SLF_WINDOW_VIEWER $<TARGET_FILE:slf_window_viewer>)
  else()
    set(SLF_WINDOW_VIEWER ${PROJECT_BINARY_DIR}/bin/slf-viewer-not-built)
  endif()
  add_test(NAME viewer.window_xvfb_session
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/window_test.sh $<TARGET_FILE:slf_tool> ${SLF_WINDOW_VIEWER}
                   ${CMAKE_CURRENT_BINARY_DIR}/window_session)
  set_tests_properties(viewer.window_xvfb_session PROPERTIES LABELS viewer SKIP_RETURN_CODE 77 TIMEOUT 120)
endif()
