# SPDX-License-Identifier: Apache-2.0
# anc::sim — the simulator above the runtime: the virtual room (image source),
# scenarios, the paper's experiments (Monte-Carlo trials on threads), Wiener
# floors (Eigen) and the secondary-path identifier. No files, no devices.
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(Threads REQUIRED)
add_library(anc_sim
  src/experiment.cpp
  src/experiment_e1.cpp
  src/experiment_e3.cpp
  src/experiment_e4.cpp
  src/image_source.cpp
  src/path_change.cpp
  src/path_identifier.cpp
  src/room.cpp
  src/scenario.cpp
  src/wiener.cpp
  src/floors.cpp)
add_library(anc::sim ALIAS anc_sim)
target_include_directories(anc_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(anc_sim PUBLIC anc::engine PRIVATE Eigen3::Eigen Threads::Threads anc::options)
# GCC 12 reports false -Wmaybe-uninitialized inside its AVX-512 intrinsic
# headers when Eigen is built with -march=native (ANC_NATIVE) on AVX-512 hosts.
if(ANC_NATIVE AND CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  set_property(SOURCE src/wiener.cpp src/floors.cpp src/experiment.cpp src/experiment_e1.cpp src/experiment_e3.cpp src/experiment_e4.cpp APPEND PROPERTY COMPILE_OPTIONS -Wno-maybe-uninitialized)
endif()
