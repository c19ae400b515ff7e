# SPDX-License-Identifier: Apache-2.0
# anc::platform — the real-time primitives: lock-free SPSC queue, denormal
# control, the ANC_REALTIME hooks. Header-only; knows nothing of DSP maths,
# files, devices or threads. The device adapters sit above the engine, in
# io/audio (anc::audio).
add_library(anc_platform INTERFACE)
add_library(anc::platform ALIAS anc_platform)
target_include_directories(anc_platform INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(anc_platform INTERFACE anc::dsp)
