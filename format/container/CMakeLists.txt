# slf_container: the .slf file (spec/slf.md): chunk layout, field description, streaming writer.
add_library(slf_container STATIC chunks.cpp chunk_io.cpp field_description.cpp field_writer.cpp mesh_chunk.cpp)
target_link_libraries(slf_container PUBLIC slf_core slf_codec slf_geometry slf_mesh glm::glm
                      PRIVATE ${SLF_ZSTD})
slf_target_defaults(slf_container)
