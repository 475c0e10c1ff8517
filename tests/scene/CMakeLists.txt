slf_add_gtest(scene_test SOURCES scene_test.cpp LIBS slf_scene slf_image slf_mesh)
# Cross-check with the converters' reader of what render_cube writes.
slf_add_gtest(scene_cube_roundtrip_test SOURCES cube_roundtrip_test.cpp LIBS slf_scene slf_converters)
# The built-in benchmark scenes, and a 4-channel field built from their exact rays.
slf_add_gtest(scene_builtin_test SOURCES builtin_test.cpp LIBS slf_scene slf_converters slf)
