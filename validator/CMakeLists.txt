# slf_validator: an independent byte-level checker of spec/slf.md (its own read path: it does
# not use the reader or the container parser). Issue codes: spec/validator.md.
add_library(slf_validator STATIC validator.cpp issues.cpp decode.cpp report.cpp)
target_link_libraries(slf_validator PUBLIC slf_core PRIVATE slf_geometry slf_mesh ${SLF_ZSTD}
                      nlohmann_json::nlohmann_json)
slf_target_defaults(slf_validator)
