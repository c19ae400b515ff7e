# SPDX-License-Identifier: Apache-2.0
cmake_minimum_required(VERSION 3.25)
project(anc VERSION 0.2.0 LANGUAGES CXX)

# Active noise control over acoustic sensor networks: diffusion multi-rate LMS.
# One target per layer, pointing one way: anc::dsp <- anc::platform <-
# anc::engine <- {anc::sim, anc::io} <- tools; anc::audio needs only
# anc::platform (tests/layering checks it). Tests, benchmarks and the CLI
# behind options. Warnings are set per target.

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

# Built from another project (add_subdirectory), the tests, benchmarks and
# tool are off unless asked for; with every ANC_WITH_* off only anc::dsp,
# anc::platform and anc::engine are built, and only a compiler is needed.
option(ANC_BUILD_TESTS "Build the unit tests" ${PROJECT_IS_TOP_LEVEL})
option(ANC_BUILD_BENCH "Build the Google Benchmark suite" ${PROJECT_IS_TOP_LEVEL})
option(ANC_BUILD_TOOLS "Build the anc command-line tool" ${PROJECT_IS_TOP_LEVEL})
set(anc_with_io_default ON)
if(DEFINED ANC_BUILD_IO)  # the option's former name
  set(anc_with_io_default ${ANC_BUILD_IO})
endif()
option(ANC_WITH_IO "Build anc::io (files, TOML; libsndfile, toml++, nlohmann-json)" ${anc_with_io_default})
option(ANC_WITH_AUDIO "Build anc::audio (devices; PortAudio, JACK)" ${anc_with_io_default})
option(ANC_WITH_SIM "Build anc::sim (simulator, experiments; Eigen)" ON)
set(ANC_BUILD_IO ${ANC_WITH_IO})  # for the code that reads the former name
if(NOT (ANC_WITH_IO AND ANC_WITH_AUDIO AND ANC_WITH_SIM))
  set(ANC_BUILD_TOOLS OFF)  # the tool needs files, devices and the simulator
endif()
if(NOT ANC_WITH_SIM)
  set(ANC_BUILD_TESTS OFF)  # the tests and benchmarks need the simulator
  set(ANC_BUILD_BENCH OFF)
endif()
option(ANC_NATIVE "Optimise for the build machine (-march=native); default is portable x86-64" OFF)
set(ANC_SANITIZE "" CACHE STRING
  "Sanitizers for every target, a list as -fsanitize= takes it: '', 'address', 'thread', 'undefined', 'address,undefined'")
option(ANC_WERROR "Warnings are errors in the project's own targets (tools/test turns it on)" OFF)
set(anc_with_python_default ON)
if(DEFINED ANC_BUILD_PYTHON)  # the option's former name: taken over once, then dropped
  message(DEPRECATION "ANC_BUILD_PYTHON is deprecated: use ANC_WITH_PYTHON")
  set(ANC_WITH_PYTHON ${ANC_BUILD_PYTHON} CACHE BOOL "" FORCE)
  unset(ANC_BUILD_PYTHON CACHE)
endif()
option(ANC_WITH_PYTHON "Build the Python module anc (python/) when Python 3 and pybind11 are found"
  ${anc_with_python_default})

# Common settings, applied target by target (never through CMAKE_CXX_FLAGS).
add_library(anc_options INTERFACE)
add_library(anc::options ALIAS anc_options)
target_compile_options(anc_options INTERFACE -Wall -Wextra -Wpedantic -Wshadow -Wconversion
  -Wno-sign-conversion -Wnon-virtual-dtor -Wold-style-cast)
if(ANC_WERROR)
  target_compile_options(anc_options INTERFACE -Werror)
endif()
if(ANC_NATIVE)
  target_compile_options(anc_options INTERFACE -march=native)
endif()
if(ANC_SANITIZE)
  string(REPLACE ";" "," anc_sanitize "${ANC_SANITIZE}")  # a CMake list works too
  target_compile_options(anc_options INTERFACE -fsanitize=${anc_sanitize} -fno-omit-frame-pointer -g)
  target_link_options(anc_options INTERFACE -fsanitize=${anc_sanitize})
  if(anc_sanitize MATCHES "undefined")
    # Undefined behaviour stops the program (and fails its test) instead of
    # printing a line and going on.
    target_compile_options(anc_options INTERFACE -fno-sanitize-recover=undefined)
  endif()
endif()

add_subdirectory(dsp)
add_subdirectory(platform)
add_subdirectory(engine)
if(ANC_WITH_IO)
  add_subdirectory(io)
elseif(ANC_WITH_AUDIO)
  add_subdirectory(io/audio)
endif()

if(ANC_BUILD_TOOLS)
  add_subdirectory(tools/anc)
endif()
if(ANC_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
# The Python module binds anc::io and anc::sim; not in sanitizer builds (an
# instrumented module cannot load into the system's interpreter).
if(ANC_WITH_PYTHON AND ANC_WITH_IO AND NOT ANC_SANITIZE)
  add_subdirectory(python)
endif()
if(ANC_BUILD_BENCH OR ANC_BUILD_TOOLS)
  add_subdirectory(bench)
endif()

# Install rules, CMake and pkg-config packages, the Debian package.
include(tools/package/install.cmake)
