# The Python package (python/) under pytest, run by Debian's /usr/bin/python3 (numpy and pytest
# from scripts/install-deps.sh; the python3 on a developer's PATH may be another one without them).
#   python.pytest   the package from the source tree over this build's lib/
#   python.install  `pip install` of it into a fresh venv (no network: --no-index), then the same
#                   tests against the installed copy and its bundled libraries
# Both read the C API tests' sample field (tests/reader). ctypes cannot load an ASan build into
# a plain interpreter, so they are no-asan.
find_program(SLF_SYSTEM_PYTHON3 python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(NOT SLF_SYSTEM_PYTHON3)
  message(STATUS "no /usr/bin/python3: the Python package's tests are not registered")
  return()
endif()
set(sample ${PROJECT_BINARY_DIR}/tests/reader/sample.slf)  # tests/reader: SLF_SAMPLE_FIELD
add_test(NAME python.pytest
         COMMAND ${CMAKE_COMMAND} -E env SLF_LIBRARY_DIR=${PROJECT_BINARY_DIR}/lib SLF_TEST_SAMPLE=${sample}
                 PYTHONPATH=${PROJECT_SOURCE_DIR}/python PYTHONDONTWRITEBYTECODE=1
                 ${SLF_SYSTEM_PYTHON3} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR})
add_test(NAME python.install
         COMMAND ${CMAKE_COMMAND} -DPYTHON=${SLF_SYSTEM_PYTHON3} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
                 -DLIBRARY_DIR=${PROJECT_BINARY_DIR}/lib -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/install-test
                 -DSAMPLE=${sample} -P ${CMAKE_CURRENT_SOURCE_DIR}/install_test.cmake)
set_tests_properties(python.pytest python.install PROPERTIES FIXTURES_REQUIRED slf_sample
                     LABELS "python;no-asan" TIMEOUT 120)
