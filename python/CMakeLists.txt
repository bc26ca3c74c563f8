# The Python package `fsrl` (docs/python.md): fsrl/__init__.py (Gymnasium-style spaces and
# KickEnv) over the extension fsrl._fsrl (pybind11, fsrl_module.cc). Built where Debian's
# pybind11-dev and a python3 interpreter are found (FSRL_PYTHON); importable from the build tree
# with PYTHONPATH=build/python, installed into the interpreter's package folder by the install step.
# Debian's interpreter, which has Debian's numpy and pytest (a pyenv one earlier on PATH may not).
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3)
endif()
find_package(Python3 COMPONENTS Interpreter Development.Module)
find_package(pybind11 CONFIG QUIET)
include(CMakeDependentOption)
# Not in sanitizer builds: the interpreter is not instrumented.
cmake_dependent_option(FSRL_PYTHON "Build the Python module fsrl (pybind11)" ON
                       "pybind11_FOUND;Python3_FOUND;NOT FSRL_SANITIZE" OFF)
if(NOT FSRL_PYTHON)
  return()
endif()
set(FSRL_PYTHON_EXECUTABLE ${Python3_EXECUTABLE} CACHE INTERNAL "The interpreter the module is built for")
pybind11_add_module(fsrl_python NO_EXTRAS fsrl_module.cc)
add_custom_command(OUTPUT ${CMAKE_BINARY_DIR}/python/fsrl/__init__.py
  COMMAND ${CMAKE_COMMAND} -E copy ${CMAKE_CURRENT_SOURCE_DIR}/fsrl/__init__.py ${CMAKE_BINARY_DIR}/python/fsrl/__init__.py
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/fsrl/__init__.py)
add_custom_target(fsrl_python_package ALL DEPENDS ${CMAKE_BINARY_DIR}/python/fsrl/__init__.py)
add_dependencies(fsrl_python fsrl_python_package)
# The interpreter's own folder for packages, below the install prefix: its last three parts
# (lib/python3.11/dist-packages on Debian), which under the default prefix /usr/local is where
# Debian's python3 looks.
execute_process(COMMAND ${Python3_EXECUTABLE} -c
                "import sysconfig, pathlib; print(pathlib.PurePosixPath(*pathlib.PurePosixPath(sysconfig.get_path('platlib')).parts[-3:]))"
                OUTPUT_VARIABLE site OUTPUT_STRIP_TRAILING_WHITESPACE)
set(FSRL_PYTHON_INSTALL_DIR "${site}" CACHE STRING "Where the install step puts the Python module, below the prefix")
set_target_properties(fsrl_python PROPERTIES OUTPUT_NAME _fsrl
  LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/python/fsrl
  INSTALL_RPATH "$ORIGIN/../../../../${CMAKE_INSTALL_LIBDIR}")
target_link_libraries(fsrl_python PRIVATE fsrl::runtime fsrl_model_tools fsrl_run fsrl_warnings)
install(TARGETS fsrl_python LIBRARY DESTINATION ${FSRL_PYTHON_INSTALL_DIR}/fsrl)
install(FILES fsrl/__init__.py DESTINATION ${FSRL_PYTHON_INSTALL_DIR}/fsrl)
