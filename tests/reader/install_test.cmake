# ctest -P script: installs the reader component into a prefix inside the build tree, then builds
# the C example (and a C++ consumer) against it through find_package(slf) and through pkg-config,
# and runs them on SAMPLE. Arguments: BUILD_DIR, SOURCE_DIR, WORK_DIR, SAMPLE, C_COMPILER.
set(prefix ${WORK_DIR}/prefix)
file(REMOVE_RECURSE ${WORK_DIR})
include(${CMAKE_CURRENT_LIST_DIR}/../run_checked.cmake)

run(${CMAKE_COMMAND} --install ${BUILD_DIR} --prefix ${prefix} --component slf_reader)

# 1. CMake package.
run(${CMAKE_COMMAND} -S ${SOURCE_DIR}/tests/reader/consumer -B ${WORK_DIR}/cmake-consumer
    -DCMAKE_PREFIX_PATH=${prefix} -DEXAMPLE_SOURCE=${SOURCE_DIR}/tests/reader/c_api_example.c
    -DCMAKE_BUILD_TYPE=Release)
run(${CMAKE_COMMAND} --build ${WORK_DIR}/cmake-consumer)
run(${WORK_DIR}/cmake-consumer/consumer_c ${SAMPLE})
run(${WORK_DIR}/cmake-consumer/consumer_cxx ${SAMPLE})

# 2. pkg-config, compiled as C with nothing but what slf.pc says.
file(GLOB pcdirs ${prefix}/lib*/pkgconfig ${prefix}/lib/*/pkgconfig)
set(ENV{PKG_CONFIG_PATH} "${pcdirs}")
execute_process(COMMAND pkg-config --cflags --libs slf OUTPUT_VARIABLE flags RESULT_VARIABLE rc
                OUTPUT_STRIP_TRAILING_WHITESPACE)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "pkg-config --cflags --libs slf failed")
endif()
separate_arguments(flags UNIX_COMMAND "${flags}")
string(REGEX MATCH "-L[^ ;]+" libflag "${flags}")
string(SUBSTRING "${libflag}" 2 -1 libdir)
run(${C_COMPILER} -std=c11 -Wall -Wextra -Wpedantic -Werror ${SOURCE_DIR}/tests/reader/c_api_example.c
    ${flags} -Wl,-rpath,${libdir} -o ${WORK_DIR}/pkgconfig_c)
run(${WORK_DIR}/pkgconfig_c ${SAMPLE})
