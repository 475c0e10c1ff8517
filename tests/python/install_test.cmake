# ctest -P script: `pip install` of python/ into a fresh venv made from the system Python with
# --system-site-packages (numpy from there), with --no-index so that nothing can be downloaded,
# then the pytest suite against the installed copy, which must use the libraries it bundled.
# Arguments: PYTHON, SOURCE_DIR, LIBRARY_DIR, WORK_DIR, SAMPLE.
file(REMOVE_RECURSE ${WORK_DIR})
include(${CMAKE_CURRENT_LIST_DIR}/../run_checked.cmake)

# A copy of the package, so that the build pip runs in it leaves the source tree alone.
file(COPY ${SOURCE_DIR}/python/ DESTINATION ${WORK_DIR}/src PATTERN build EXCLUDE PATTERN "*.egg-info" EXCLUDE
     PATTERN __pycache__ EXCLUDE)
run(${PYTHON} -m venv --system-site-packages --without-pip ${WORK_DIR}/venv)
run(${CMAKE_COMMAND} -E env SLF_LIBRARY_DIR=${LIBRARY_DIR} PIP_NO_INDEX=1 PIP_DISABLE_PIP_VERSION_CHECK=1
    ${WORK_DIR}/venv/bin/python -m pip install --no-index --no-cache-dir ${WORK_DIR}/src)
# The wheel pip builds bundles the C libraries, so it must say it is for this platform only.
run(${CMAKE_COMMAND} -E env SLF_LIBRARY_DIR=${LIBRARY_DIR} PIP_NO_INDEX=1 PIP_DISABLE_PIP_VERSION_CHECK=1
    ${WORK_DIR}/venv/bin/python -m pip wheel --no-index --no-deps --no-build-isolation --no-cache-dir
    -w ${WORK_DIR}/wheel ${WORK_DIR}/src)
file(GLOB wheels ${WORK_DIR}/wheel/slf-*.whl)
list(LENGTH wheels n)
if(NOT n EQUAL 1 OR NOT wheels MATCHES "-py3-none-linux_[a-z0-9_]+\\.whl$")
  message(FATAL_ERROR "expected one platform wheel (py3-none-linux_*), got: ${wheels}")
endif()
# The installed copy, with nothing pointing at the build.
run(${CMAKE_COMMAND} -E env --unset=SLF_LIBRARY_DIR --unset=PYTHONPATH SLF_TEST_SAMPLE=${SAMPLE}
    SLF_EXPECT_INSTALLED=${WORK_DIR}/venv PYTHONDONTWRITEBYTECODE=1
    ${WORK_DIR}/venv/bin/python -m pytest -q -p no:cacheprovider ${SOURCE_DIR}/tests/python)
