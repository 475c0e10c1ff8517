"""Installs the slf Python package: ``pip install ./python`` (no network: setuptools and wheel
from the system, nothing downloaded; there is deliberately no pyproject.toml, whose isolated
build would fetch setuptools).

The package loads libslf.so.1 and libslf_validate.so.1 through ctypes. When a build of them is
found, copies go into the package (slf/_lib/), so the installed package needs nothing else:
the folder named by SLF_LIBRARY_DIR, else ../build/release/lib. Without one, the package finds
the libraries at run time (SLF_LIBRARY_DIR, or the system loader after ``cmake --install``).
"""
import os
import shutil

from setuptools import setup
from setuptools.command.build_py import build_py

HERE = os.path.dirname(os.path.abspath(__file__))
LIBRARIES = ("libslf.so.1", "libslf_validate.so.1")


def library_dir():
    for d in (os.environ.get("SLF_LIBRARY_DIR"), os.path.join(HERE, "..", "build", "release", "lib")):
        if d and all(os.path.exists(os.path.join(d, name)) for name in LIBRARIES):
            return d
    return None


class BuildWithLibraries(build_py):
    """build_py, plus copies of the C libraries in slf/_lib/ when a build is found."""

    def run(self):
        super().run()
        d = library_dir()
        if d is None:
            print("slf: no libslf.so.1 build found (set SLF_LIBRARY_DIR); the package will look for it at run time")
            return
        target = os.path.join(self.build_lib, "slf", "_lib")
        os.makedirs(target, exist_ok=True)
        for name in LIBRARIES:
            # Resolve the soname link: the wheel holds the file itself under the soname.
            shutil.copyfile(os.path.realpath(os.path.join(d, name)), os.path.join(target, name))
        print(f"slf: bundled {', '.join(LIBRARIES)} from {os.path.realpath(d)}")


try:
    from wheel.bdist_wheel import bdist_wheel
except ImportError:  # no wheel package: pip then installs without building a wheel
    bdist_wheel = None

if bdist_wheel is not None:

    class PlatformWheel(bdist_wheel):
        """A wheel that bundles the C libraries is for this platform only (py3-none-linux_x86_64,
        say: ctypes needs no Python ABI); without them it stays pure (py3-none-any)."""

        def finalize_options(self):
            super().finalize_options()
            self.root_is_pure = library_dir() is None

        def get_tag(self):
            python, abi, platform = super().get_tag()
            return (python, abi, platform) if self.root_is_pure else ("py3", "none", platform)


setup(
    name="slf",
    version="1.0.0",
    description="Read spherical light field (.slf) files: numpy over the slf C API",
    packages=["slf"],
    python_requires=">=3.9",
    install_requires=[],  # numpy: the system's (python3-numpy); listing it would make pip look for it
    cmdclass={"build_py": BuildWithLibraries, **({"bdist_wheel": PlatformWheel} if bdist_wheel else {})},
    zip_safe=False,
)
