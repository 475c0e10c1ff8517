# slf_container: the .slf file (spec/slf.md): chunk layout, field description, streaming writer.
add_library(slf_container STATIC chunks.cpp chunk_io.cpp field_description.cpp field_writer.cpp mesh_chunk.cpp shard.cpp)
# Shared zstd where there is one: Debian's libzstd.a is not position-independent, and this
# library also goes into the shared libslf.so (reader/).
if(TARGET zstd::libzstd_shared)
  set(SLF_CONTAINER_ZSTD zstd::libzstd_shared)
else()
  set(SLF_CONTAINER_ZSTD ${SLF_ZSTD})
endif()
target_link_libraries(slf_container PUBLIC slf_core slf_codec slf_geometry slf_mesh glm::glm
                      PRIVATE ${SLF_CONTAINER_ZSTD})
slf_target_defaults(slf_container)
