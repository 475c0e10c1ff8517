# ctest -P script: installs the reader component into a prefix inside the build tree, then builds
# the C example and the README's C and C++ programs against it through find_package(slf) and
# through pkg-config, runs them on SAMPLE, and runs the README's Python program on it over the
# installed libraries. Arguments: BUILD_DIR, SOURCE_DIR, WORK_DIR, SAMPLE, C_COMPILER, PYTHON
# (empty: the Python program is not run).
set(prefix ${WORK_DIR}/prefix)
file(REMOVE_RECURSE ${WORK_DIR})
include(${CMAKE_CURRENT_LIST_DIR}/../run_checked.cmake)

run(${CMAKE_COMMAND} --install ${BUILD_DIR} --prefix ${prefix} --component slf_reader)
run(${CMAKE_COMMAND} --install ${BUILD_DIR} --prefix ${prefix} --component slf_python)

# Only the public headers are installed: nothing of format/, no slf/advanced.h or slf/lod.h.
file(GLOB_RECURSE headers RELATIVE ${prefix}/include ${prefix}/include/*)
list(SORT headers)
set(public_headers "slf.h;slf/export.h;slf/field.h;slf/limits.h;slf/mesh_intersector.h;slf/status.h;slf/types.h;slf_validate.h")
if(NOT headers STREQUAL public_headers)
  message(FATAL_ERROR "installed headers: ${headers}; expected the public ones: ${public_headers}")
endif()

# The README's examples ("Reading fields in your own tools"): each is the fenced block after a
# "<!-- tested: NAME -->" line, written to WORK_DIR/NAME.
file(READ ${SOURCE_DIR}/README.md readme)
function(readme_block name)
  string(FIND "${readme}" "<!-- tested: ${name} -->" at)
  if(at EQUAL -1)
    message(FATAL_ERROR "README.md has no block marked <!-- tested: ${name} -->")
  endif()
  string(SUBSTRING "${readme}" ${at} -1 rest)
  string(FIND "${rest}" "```" open)
  string(SUBSTRING "${rest}" ${open} -1 rest)
  string(FIND "${rest}" "\n" eol)  # past the fence's language tag
  math(EXPR eol "${eol} + 1")
  string(SUBSTRING "${rest}" ${eol} -1 rest)
  string(FIND "${rest}" "\n```" close)
  if(close EQUAL -1)
    message(FATAL_ERROR "README.md: the block ${name} is not closed")
  endif()
  string(SUBSTRING "${rest}" 0 ${close} code)
  file(WRITE ${WORK_DIR}/${name} "${code}\n")
endfunction()
foreach(name readme_example.c readme_example.cpp readme_example.py)
  readme_block(${name})
endforeach()

# 1. CMake package.
run(${CMAKE_COMMAND} -S ${SOURCE_DIR}/tests/reader/consumer -B ${WORK_DIR}/cmake-consumer
    -DCMAKE_PREFIX_PATH=${prefix} -DEXAMPLE_SOURCE=${SOURCE_DIR}/tests/reader/c_api_example.c
    -DREADME_C=${WORK_DIR}/readme_example.c -DREADME_CXX=${WORK_DIR}/readme_example.cpp
    -DCMAKE_BUILD_TYPE=Release)
run(${CMAKE_COMMAND} --build ${WORK_DIR}/cmake-consumer)
run(${WORK_DIR}/cmake-consumer/consumer_c ${SAMPLE})
run(${WORK_DIR}/cmake-consumer/consumer_cxx ${SAMPLE})
run(${WORK_DIR}/cmake-consumer/readme_c ${SAMPLE})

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
run(${C_COMPILER} -std=c11 -Wall -Wextra -Wpedantic -Werror ${WORK_DIR}/readme_example.c
    ${flags} -Wl,-rpath,${libdir} -o ${WORK_DIR}/pkgconfig_readme_c)
run(${WORK_DIR}/pkgconfig_readme_c ${SAMPLE})

# 3. The README's Python program with the installed package, which finds the installed libraries
# by itself.
if(PYTHON)
  file(GLOB_RECURSE init ${prefix}/*.py)
  list(FILTER init INCLUDE REGEX "/slf/__init__\\.py$")
  get_filename_component(package ${init} DIRECTORY)
  get_filename_component(site ${package} DIRECTORY)
  run(${CMAKE_COMMAND} -E env --unset=SLF_LIBRARY_DIR PYTHONPATH=${site} PYTHONDONTWRITEBYTECODE=1
      ${PYTHON} ${WORK_DIR}/readme_example.py ${SAMPLE})
endif()
