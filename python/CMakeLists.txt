# `cmake --install` of the Python package (component slf_python) beside the libraries (component
# slf_reader): into SLF_PYTHON_INSTALL_DIR under the prefix, Debian's site folder for a local
# prefix (lib/python3.X/dist-packages, on sys.path for /usr/local). The installed package finds
# the libraries through slf/_install.py: the library folder relative to the package's own.
# (`pip install ./python` is the other way in; python/README.md.)
find_program(SLF_PYTHON3_FOR_INSTALL python3 PATHS /usr/bin NO_DEFAULT_PATH)
set(default_dir lib/python3/dist-packages)
if(SLF_PYTHON3_FOR_INSTALL)
  execute_process(COMMAND ${SLF_PYTHON3_FOR_INSTALL} -c
                  "import sys; print('lib/python%d.%d/dist-packages' % sys.version_info[:2])"
                  OUTPUT_VARIABLE default_dir OUTPUT_STRIP_TRAILING_WHITESPACE)
endif()
set(SLF_PYTHON_INSTALL_DIR ${default_dir} CACHE PATH "Where cmake --install puts the slf Python package (under the prefix)")
file(RELATIVE_PATH library_dir /prefix/${SLF_PYTHON_INSTALL_DIR}/slf /prefix/${CMAKE_INSTALL_LIBDIR})
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/_install.py
     "# Written by cmake (python/CMakeLists.txt): the libraries' folder relative to this package's.\n"
     "LIBRARY_DIR = \"${library_dir}\"\n")
install(FILES slf/__init__.py slf/_capi.py ${CMAKE_CURRENT_BINARY_DIR}/_install.py
        DESTINATION ${SLF_PYTHON_INSTALL_DIR}/slf COMPONENT slf_python)
