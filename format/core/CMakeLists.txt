add_library(slf_core STATIC status.cpp crc32c.cpp parallel.cpp progress.cpp file_io.cpp memory.cpp)
target_include_directories(slf_core PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_link_libraries(slf_core PUBLIC slf_public_headers Threads::Threads)
slf_target_defaults(slf_core)
