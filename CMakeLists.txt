cmake_minimum_required(VERSION 3.25)
project(slf VERSION 1.0.0 LANGUAGES C CXX
        DESCRIPTION "Spherical light field toolkit (Ihm, Park, Lee 1997)")

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_C_STANDARD 11)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(SLF_BUILD_TESTS "Build the test suite" ON)
option(SLF_BUILD_BENCH "Build the Google Benchmark suites" ON)
option(SLF_BUILD_FUZZERS "Build libFuzzer targets (needs clang)" OFF)
option(SLF_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(SLF_SANITIZE_THREAD "Build with ThreadSanitizer (the tsan preset: the reader's concurrency stress test)" OFF)

include(GNUInstallDirs)

# Hidden by default: the installed shared libraries (libslf.so, libslf_validate.so) export
# what SLF_API (include/slf/export.h) marks and their version scripts let through, the slf_*
# C API and the slf:: public C++ API; the static libraries inside them export nothing.
set(CMAKE_C_VISIBILITY_PRESET hidden)
set(CMAKE_CXX_VISIBILITY_PRESET hidden)
set(CMAKE_VISIBILITY_INLINES_HIDDEN ON)
include(cmake/SlfWarnings.cmake)

find_package(Threads REQUIRED)
find_package(OpenEXR 3.1 CONFIG REQUIRED)
find_package(draco 1.5 CONFIG REQUIRED)
find_package(zstd CONFIG REQUIRED)
find_package(glm CONFIG REQUIRED)
find_package(PNG REQUIRED)
find_package(TIFF REQUIRED)
find_package(nlohmann_json 3 CONFIG REQUIRED)
find_package(CLI11 CONFIG REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(OSMESA REQUIRED IMPORTED_TARGET osmesa)

if(TARGET draco::draco_static)
  set(SLF_DRACO draco::draco_static)
else()
  set(SLF_DRACO draco::draco)
endif()
if(TARGET zstd::libzstd_static)
  set(SLF_ZSTD zstd::libzstd_static)
else()
  set(SLF_ZSTD zstd::libzstd_shared)
endif()

if(SLF_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()
if(SLF_SANITIZE_THREAD)
  add_compile_options(-fsanitize=thread -fno-omit-frame-pointer)
  add_link_options(-fsanitize=thread)
endif()

# Layers, bottom first: each folder depends only on the ones above it in this list.
# include/slf/: the public vocabulary (Status, the value types, limits, SLF_API), installed
# with the reader and used by every layer.
add_library(slf_public_headers INTERFACE)
target_include_directories(slf_public_headers INTERFACE $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>)
add_subdirectory(format)      # core, geometry, codec, image and mesh files, rays and camera, the .slf container
add_subdirectory(reader)      # public reader library and C API (slf::slf)
add_subdirectory(converters)  # slabs, lumigraphs, camera grids -> fields; exporters
add_subdirectory(scene)       # ray-cast scenes: ground truth and synthetic sources
add_subdirectory(validator)   # independent byte-level checker of spec/slf.md
add_subdirectory(viewer)      # object-space OpenGL renderer (OSMesa)
add_subdirectory(bench/report) # what `slf bench` measures with (its JPEG baseline: libjpeg)
add_subdirectory(cli)         # the `slf` tool
add_subdirectory(python)      # the Python package's install rules (python/README.md)

if(SLF_BUILD_TESTS)
  enable_testing()
  find_package(GTest CONFIG REQUIRED)
  include(GoogleTest)
  add_subdirectory(tests)
endif()
if(SLF_BUILD_BENCH)
  find_package(benchmark CONFIG REQUIRED)
  add_subdirectory(bench)
endif()
if(SLF_BUILD_FUZZERS)
  add_subdirectory(tests/fuzz)
endif()
