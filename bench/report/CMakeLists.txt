# slf_bench_sources: what `slf bench` measures fields and baselines with (bench_sources.h,
# spec/bench.md): the sampled field and its replay, and the baselines' colour sources, the
# JPEG one through libjpeg. Built with the tool whether or not the benchmarks are.
find_package(JPEG REQUIRED)  # libjpeg-dev (libjpeg62-turbo)
if(TARGET zstd::libzstd_shared)
  set(SLF_BENCH_SOURCES_ZSTD zstd::libzstd_shared)
else()
  set(SLF_BENCH_SOURCES_ZSTD ${SLF_ZSTD})
endif()
add_library(slf_bench_sources STATIC bench_sources.cpp)
target_link_libraries(slf_bench_sources PUBLIC slf_rays slf_converters slf_viewer slf_geometry slf_core glm::glm
                      PRIVATE slf_image JPEG::JPEG ${SLF_BENCH_SOURCES_ZSTD})
slf_target_defaults(slf_bench_sources)
