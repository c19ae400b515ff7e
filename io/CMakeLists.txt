# SPDX-License-Identifier: Apache-2.0
# anc::io — files: taps files, the TOML configuration, sound files
# (libsndfile) and the offline streaming pipeline (reader, engine and writer
# threads). Adapts the outside world to the engine; the audio devices are
# anc::audio in audio/.
find_package(tomlplusplus REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(SNDFILE REQUIRED IMPORTED_TARGET sndfile)
find_package(Threads REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
add_library(anc_io
  src/taps_file.cpp
  src/config.cpp
  src/toml_section.cpp
  src/sound_file.cpp
  src/offline.cpp
  src/outputs.cpp
  src/text_file.cpp)
add_library(anc::io ALIAS anc_io)
target_include_directories(anc_io PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
# toml++ is public: anc/io/toml_section.hpp hands out toml::table.
target_link_libraries(anc_io PUBLIC anc::engine Threads::Threads tomlplusplus::tomlplusplus
  PRIVATE anc::options PkgConfig::SNDFILE nlohmann_json::nlohmann_json)
if(ANC_WITH_AUDIO)
  add_subdirectory(audio)
endif()
# The transports of networked nodes (anc::net, ZeroMQ).
add_subdirectory(net)
