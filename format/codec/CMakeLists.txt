# slf_codec: see the header files in this folder.
add_library(slf_codec STATIC unit_codec.cpp haar.cpp vq.cpp unit_layout.cpp)
target_link_libraries(slf_codec PUBLIC slf_core)
slf_target_defaults(slf_codec)
