# SPDX-License-Identifier: Apache-2.0
# anc::anc — the umbrella: anc/anc.hpp and every library layer but the audio
# devices. Its own include folder, so that a user of anc::engine alone never
# sees a header that needs the layers above.
add_library(anc_umbrella INTERFACE)
add_library(anc::anc ALIAS anc_umbrella)
target_include_directories(anc_umbrella INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(anc_umbrella INTERFACE anc::engine anc::sim anc::io)
