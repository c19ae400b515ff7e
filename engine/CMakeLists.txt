# SPDX-License-Identifier: Apache-2.0
# anc::engine — the real-time runtime: network and combination rules, the
# engines (f32/f64, Q15), control, telemetry and the SIMD kernels. No files, no
# devices, no Eigen, no threads (tests/layering checks it); the simulator
# that needs those is anc::sim in sim/.
add_library(anc_engine
  src/engine.cpp
  src/engine_q15.cpp
  src/node.cpp
  src/reference_backend.cpp
  src/coupled_backend.cpp
  src/optimized_backends.cpp
  src/validate.cpp
  src/soa_core.cpp
  src/soa_kernel_f32.cpp
  src/soa_kernel_f64.cpp
  src/taps_core.cpp
  src/taps_kernel.cpp
  src/simd_dispatch.cpp
  src/network.cpp)
add_library(anc::engine ALIAS anc_engine)
target_include_directories(anc_engine PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(anc_engine PUBLIC anc::dsp anc::platform PRIVATE anc::options)

# SIMD: Google Highway (Debian libhwy-dev). The Highway kernels
# (src/*_kernel*.cpp) are compiled by foreach_target.h once per target and
# dispatched at run time (src/simd_dispatch.hpp); they include themselves
# through HWY_TARGET_INCLUDE, relative to src/. Left out, as they would only
# add compile time: SSSE3 (no SSE4.1), and AVX3_DL, whose extra instructions
# (VNNI, VBMI2, ...) are integer ones the float kernels never use, so that
# its code would be the AVX3 code again (those CPUs run the AVX3 kernels).
find_package(hwy REQUIRED CONFIG)
target_link_libraries(anc_engine PRIVATE hwy::hwy)
target_include_directories(anc_engine PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_compile_definitions(anc_engine PRIVATE "HWY_DISABLED_TARGETS=(HWY_SSSE3|HWY_AVX3_DL)")

# The reference backend is the oracle of the exact variants, and soa_core.cpp
# sums the weight energies after a trip in its order: no FP contraction there
# either (nor in the networked node's combine, which sums as the reference
# does), so that on targets with FMA in the base instruction set (aarch64)
# they do not fuse what the exact kernels round twice (GCC contracts by
# default in C++ even with -std=c++20).
set_source_files_properties(src/reference_backend.cpp src/coupled_backend.cpp src/soa_core.cpp src/node.cpp PROPERTIES COMPILE_OPTIONS "-ffp-contract=off")
# The SoA kernel: both variants fuse where the source says so (MulAdd, the
# fast one only) and nowhere else, so the exact one matches the scalar
# reference path bit for bit on every target.
set_source_files_properties(src/soa_kernel_f32.cpp src/soa_kernel_f64.cpp PROPERTIES COMPILE_OPTIONS "-ffp-contract=off;-Wno-psabi")
# The node-major kernel fuses where its source says so (MulAdd) and nowhere
# else, so its results do not depend on the compiler. It loops over runtime
# tap counts; unrolled it is faster at large sizes (docs/performance.md).
set_source_files_properties(src/taps_kernel.cpp PROPERTIES COMPILE_OPTIONS "-ffp-contract=off;-Wno-psabi;-funroll-loops")
if(ANC_WITH_SIM)
  add_subdirectory(sim)
endif()
if(ANC_WITH_SIM AND ANC_WITH_IO)
  add_subdirectory(umbrella)
endif()
