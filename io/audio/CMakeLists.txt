# SPDX-License-Identifier: Apache-2.0
# anc::audio — device adapters: the PortAudio duplex stream (`anc live`,
# `anc identify`, `anc devices`) and the JACK client (`anc plant`). Each runs a
# caller's block processor in its callback and knows nothing of the engine.
find_package(PkgConfig REQUIRED)
pkg_check_modules(PORTAUDIO REQUIRED IMPORTED_TARGET portaudio-2.0)
pkg_check_modules(JACK REQUIRED IMPORTED_TARGET jack)
add_library(anc_audio src/audio_stream.cpp src/jack_client.cpp)
add_library(anc::audio ALIAS anc_audio)
target_include_directories(anc_audio PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(anc_audio PUBLIC anc::platform PRIVATE PkgConfig::PORTAUDIO PkgConfig::JACK anc::options)
