# SPDX-License-Identifier: Apache-2.0
# anc::dsp — signal-processing kernels. Header-only, freestanding-friendly:
# no heap (callers provide storage), no exceptions, no I/O.
add_library(anc_dsp INTERFACE)
add_library(anc::dsp ALIAS anc_dsp)
target_include_directories(anc_dsp INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_features(anc_dsp INTERFACE cxx_std_20)
