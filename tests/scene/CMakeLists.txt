slf_add_gtest(scene_test SOURCES scene_test.cpp LIBS slf_scene slf_image slf_mesh)
