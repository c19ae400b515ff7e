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
  src/soa_kernel_generic.cpp
  src/soa_kernel_fast_generic.cpp
  src/taps_core.cpp
  src/taps_kernel.cpp
  src/simd_dispatch.cpp
  src/network.cpp)
add_library(anc::engine ALIAS anc_engine)
target_include_directories(anc_engine PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(anc_engine PUBLIC anc::dsp anc::platform PRIVATE anc::options)

# SIMD: Google Highway (Debian libhwy-dev). The Highway kernels
# (src/*_kernel.cpp) are compiled by foreach_target.h once per target and
# dispatched at run time (src/simd_dispatch.hpp); they include themselves
# through HWY_TARGET_INCLUDE, relative to src/. SSSE3 (no SSE4.1) is left
# out: it would only add compile time.
find_package(hwy REQUIRED CONFIG)
target_link_libraries(anc_engine PRIVATE hwy::hwy)
target_include_directories(anc_engine PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_compile_definitions(anc_engine PRIVATE HWY_DISABLED_TARGETS=HWY_SSSE3)

# The reference backend is the oracle of the exact variants, and soa_core.cpp
# sums the weight energies after a trip in its order: no FP contraction there
# either (nor in the networked node's combine, which sums as the reference
# does), so that on targets with FMA in the base instruction set (aarch64)
# they do not fuse what the exact kernels round twice (GCC contracts by
# default in C++ even with -std=c++20).
set_source_files_properties(src/reference_backend.cpp src/coupled_backend.cpp src/soa_core.cpp src/node.cpp PROPERTIES COMPILE_OPTIONS "-ffp-contract=off")
# The SoA kernels: one translation unit per instruction set and variant,
# dispatched at run time (soa_select). The exact variants have no FP
# contraction, so they match the scalar reference path bit for bit on the
# portable build; the fast variants contract into FMAs.
set_source_files_properties(src/soa_kernel_generic.cpp src/soa_kernel_avx2.cpp src/soa_kernel_avx512.cpp
  PROPERTIES COMPILE_OPTIONS "-ffp-contract=off;-Wno-psabi")
# Under AddressSanitizer they do not: contraction across statements is done
# per basic block, and the sanitizer's shadow checks split the blocks of the
# block loop's paths at different places, so an a·b + c fuses into an FMA in
# one path and not in another, and a stream cut into blocks of 1 differs by
# an ulp from one cut into blocks of 64. That build checks memory and
# undefined behaviour (the block-split and reference tests run there too);
# the fused kernels' results are the GCC build's tests.
set(anc_fast_contract "-ffp-contract=fast")
if(ANC_SANITIZE MATCHES "address")
  set(anc_fast_contract "-ffp-contract=off")
endif()
set_source_files_properties(src/soa_kernel_fast_generic.cpp src/soa_kernel_fast_avx2.cpp src/soa_kernel_fast_avx512.cpp
  PROPERTIES COMPILE_OPTIONS "${anc_fast_contract};-Wno-psabi")
# The node-major kernel fuses where its source says so (MulAdd) and nowhere
# else, so its results do not depend on the compiler. It loops over runtime
# tap counts; unrolled it is faster at large sizes (docs/performance.md).
set_source_files_properties(src/taps_kernel.cpp PROPERTIES COMPILE_OPTIONS "-ffp-contract=off;-Wno-psabi;-funroll-loops")
# The AVX2 and AVX-512 builds of the kernels exist on x86 only (soa_core.hpp,
# ANC_ISA_KERNELS); elsewhere the generic ones run.
if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64|i.86")
  target_sources(anc_engine PRIVATE
    src/soa_kernel_avx2.cpp src/soa_kernel_avx512.cpp
    src/soa_kernel_fast_avx2.cpp src/soa_kernel_fast_avx512.cpp)
  foreach(v soa_kernel_ soa_kernel_fast_)
    set_property(SOURCE src/${v}avx2.cpp APPEND PROPERTY COMPILE_OPTIONS -mavx2 -mfma)
    set_property(SOURCE src/${v}avx512.cpp APPEND PROPERTY COMPILE_OPTIONS
      -mavx512f -mavx512vl -mavx512dq -mavx2 -mfma)
  endforeach()
endif()
if(ANC_WITH_SIM)
  add_subdirectory(sim)
endif()
if(ANC_WITH_SIM AND ANC_WITH_IO)
  add_subdirectory(umbrella)
endif()
