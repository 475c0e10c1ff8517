"""pytest setup for the slf Python package. ctest (tests/python/CMakeLists.txt) sets
SLF_TEST_SAMPLE to the C API tests' sample field (tests/reader/make_sample_field.cpp: 18
vertices, directional level 4, a tetrahedron proxy) and SLF_LIBRARY_DIR to the build's lib/."""
import os

import pytest


@pytest.fixture(scope="session")
def sample_path():
    path = os.environ.get("SLF_TEST_SAMPLE", "build/release/tests/reader/sample.slf")
    if not os.path.exists(path):
        pytest.fail(f"no sample field at {path}: run through ctest, or set SLF_TEST_SAMPLE "
                    "(build/release/tests/reader/slf_make_sample_field OUT.slf writes one)")
    return path


@pytest.fixture
def field(sample_path):
    import slf
    with slf.open(sample_path) as f:
        yield f
