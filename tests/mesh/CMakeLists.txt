slf_add_gtest(mesh_test SOURCES draco_test.cpp ply_obj_test.cpp LIBS slf_mesh ${SLF_DRACO})
