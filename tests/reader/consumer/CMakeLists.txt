# A third-party project using the installed slf package (tests/reader/install_test.cmake).
cmake_minimum_required(VERSION 3.16)
project(slf_consumer LANGUAGES C CXX)
find_package(slf 1.0 CONFIG REQUIRED)
add_executable(consumer_c ${EXAMPLE_SOURCE})
target_link_libraries(consumer_c PRIVATE slf::slf)
# The README's C and C++ programs, copied out of README.md by install_test.cmake.
add_executable(readme_c ${README_C})
target_link_libraries(readme_c PRIVATE slf::slf)
add_executable(consumer_cxx ${README_CXX})
set_target_properties(consumer_cxx PROPERTIES CXX_STANDARD 20)
target_link_libraries(consumer_cxx PRIVATE slf::slf)
