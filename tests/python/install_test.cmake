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
# The installed copy, with nothing pointing at the build.
run(${CMAKE_COMMAND} -E env --unset=SLF_LIBRARY_DIR --unset=PYTHONPATH SLF_TEST_SAMPLE=${SAMPLE}
    SLF_EXPECT_INSTALLED=${WORK_DIR}/venv PYTHONDONTWRITEBYTECODE=1
    ${WORK_DIR}/venv/bin/python -m pytest -q -p no:cacheprovider ${SOURCE_DIR}/tests/python)
