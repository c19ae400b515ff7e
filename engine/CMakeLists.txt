# anc::engine — network, engine, Wiener bound, scenarios. No files, no devices.
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
add_library(anc_engine
  src/engine.cpp
  src/engine_q15.cpp
  src/experiment.cpp
  src/soa_core.cpp
  src/soa_kernel_generic.cpp
  src/soa_kernel_avx2.cpp
  src/soa_kernel_avx512.cpp
  src/network.cpp
  src/path_identifier.cpp
  src/room.cpp
  src/scenario.cpp
  src/wiener.cpp)
add_library(anc::engine ALIAS anc_engine)
target_include_directories(anc_engine PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(anc_engine PUBLIC anc::dsp anc::platform PRIVATE Eigen3::Eigen anc::options)

# The SoA kernels: one translation unit per instruction set, dispatched at run
# time (soa_select). No FP contraction, so they match the scalar reference path
# bit for bit on the portable build.
set_source_files_properties(src/soa_kernel_generic.cpp src/soa_kernel_avx2.cpp src/soa_kernel_avx512.cpp
  PROPERTIES COMPILE_OPTIONS "-ffp-contract=off;-Wno-psabi")
if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64|i.86")
  set_property(SOURCE src/soa_kernel_avx2.cpp APPEND PROPERTY COMPILE_OPTIONS -mavx2 -mfma)
  set_property(SOURCE src/soa_kernel_avx512.cpp APPEND PROPERTY COMPILE_OPTIONS -mavx512f -mavx512vl -mavx512dq -mavx2 -mfma)
endif()
