# slf_mesh: PLY, OBJ and Draco triangle meshes. See spec/files.md.
add_library(slf_mesh STATIC mesh.cpp draco.cpp ply.cpp obj.cpp)
target_link_libraries(slf_mesh PUBLIC slf_core glm::glm PRIVATE ${SLF_DRACO})
slf_target_defaults(slf_mesh)
