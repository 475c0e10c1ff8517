slf_add_gtest(converters_sources_test
  SOURCES lid_test.cpp lif_test.cpp inputs_test.cpp slab_geometry_test.cpp slab_source_test.cpp test_util.cpp
  LIBS slf_converters)
slf_add_gtest(converters_build_test
  SOURCES build_test.cpp test_util.cpp
  LIBS slf_converters slf)
# Replaces the global operator new to measure the heap: its own binary (skips itself under ASan).
slf_add_gtest(converters_memory_test
  SOURCES memory_test.cpp test_util.cpp
  LIBS slf_converters)
slf_add_gtest(converters_depth_test
  SOURCES depth_test.cpp volume_fit_test.cpp test_util.cpp
  LIBS slf_converters)
# slf export --only: the chosen cameras' images and their PSNR.
slf_add_gtest(converters_export_cameras_test
  SOURCES export_cameras_test.cpp test_util.cpp
  LIBS slf_converters slf)
