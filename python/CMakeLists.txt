# SPDX-License-Identifier: Apache-2.0
# The Python module `anc` (pybind11 + NumPy): thin bindings over anc::io
# (configuration, offline processing), the engines and anc::sim (scenarios,
# Wiener floors, experiments). The package is assembled in the build tree
# (PYTHONPATH=<build>/python) and installed with `cmake --install` into
# ANC_PYTHON_INSTALL_DIR. Built only when Python 3 with its development
# files and pybind11 are found (Debian: python3-dev, pybind11-dev).

# Debian's interpreter first: a pyenv or virtualenv python earlier on PATH
# would build a module the system python cannot import. -DPython3_EXECUTABLE
# overrides it.
if(NOT Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3)
endif()
find_package(Python3 COMPONENTS Interpreter Development.Module)
if(Python3_FOUND)
  find_package(pybind11 2.6 CONFIG QUIET)
endif()
if(NOT Python3_FOUND OR NOT pybind11_FOUND)
  message(STATUS "anc: Python module not built (needs Python 3 development files and pybind11: "
                 "python3-dev pybind11-dev)")
  return()
endif()
if(NOT TARGET anc_sim OR NOT TARGET anc_io)
  message(STATUS "anc: Python module not built (needs anc::io and anc::sim)")
  return()
endif()
message(STATUS "anc: Python module for ${Python3_EXECUTABLE} (${Python3_VERSION})")

# The static libraries end up inside a shared module.
set_target_properties(anc_engine anc_sim anc_io PROPERTIES POSITION_INDEPENDENT_CODE ON)

set(anc_py_dir ${CMAKE_CURRENT_BINARY_DIR}/anc)
pybind11_add_module(anc_python MODULE NO_EXTRAS src/module.cpp src/config.cpp src/engine.cpp src/sim.cpp)
set_target_properties(anc_python PROPERTIES OUTPUT_NAME _anc LIBRARY_OUTPUT_DIRECTORY ${anc_py_dir})
target_link_libraries(anc_python PRIVATE anc::options anc::io anc::sim)

# The pure-Python files beside the extension, so the build tree is importable.
set(anc_py_files __init__.py scenario.py)
foreach(f IN LISTS anc_py_files)
  configure_file(anc/${f} ${anc_py_dir}/${f} COPYONLY)
endforeach()

# Installed into the interpreter's path under the prefix: /usr ->
# lib/python3/dist-packages (Debian's own modules, as in the .deb), any other
# prefix -> lib/python3.X/dist-packages (on Debian's sys.path for
# /usr/local). Recomputed when the prefix changes, unless set.
if(CMAKE_INSTALL_PREFIX STREQUAL "/usr")
  set(anc_py_default lib/python3/dist-packages)
else()
  set(anc_py_default lib/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/dist-packages)
endif()
set(ANC_PYTHON_INSTALL_DIR "" CACHE STRING
  "Where `cmake --install` puts the Python package anc (relative to CMAKE_INSTALL_PREFIX, or absolute; empty: by the prefix)")
set(anc_py_install_dir ${ANC_PYTHON_INSTALL_DIR})
if(NOT anc_py_install_dir OR anc_py_install_dir MATCHES "^lib/python3(\\.[0-9]+)?/dist-packages$")
  set(anc_py_install_dir ${anc_py_default})
endif()
install(TARGETS anc_python LIBRARY DESTINATION ${anc_py_install_dir}/anc COMPONENT python)
list(TRANSFORM anc_py_files PREPEND anc/)
install(FILES ${anc_py_files} DESTINATION ${anc_py_install_dir}/anc COMPONENT python)

if(ANC_BUILD_TESTS AND TARGET anc)
  # pytest (python3-pytest) on the build tree's package, one ctest test per
  # file (they run in parallel); the label selects them (ctest -L python).
  # Sanitizer builds do not build the module, so they have none of them.
  foreach(t config engine sim)
    add_test(NAME python_${t}
      COMMAND ${CMAKE_COMMAND} -E env PYTHONPATH=${CMAKE_CURRENT_BINARY_DIR} PYTHONDONTWRITEBYTECODE=1 ANC_EXE=$<TARGET_FILE:anc>
              ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/tests/test_${t}.py)
    set_tests_properties(python_${t} PROPERTIES LABELS python TIMEOUT 300)
  endforeach()
endif()
