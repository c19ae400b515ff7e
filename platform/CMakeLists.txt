# anc::platform — the real-time boundary: lock-free SPSC queue, denormal
# control. Knows nothing of DSP maths, files or audio devices.
add_library(anc_platform INTERFACE)
add_library(anc::platform ALIAS anc_platform)
target_include_directories(anc_platform INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(anc_platform INTERFACE anc::dsp)
find_package(Threads REQUIRED)
target_link_libraries(anc_platform INTERFACE Threads::Threads)

# anc::platform_audio — PortAudio duplex stream running the engine in its
# callback (a real library; anc::platform above stays header-only).
find_package(PkgConfig REQUIRED)
pkg_check_modules(PORTAUDIO REQUIRED IMPORTED_TARGET portaudio-2.0)
# ... and the JACK client that `anc plant` runs the virtual room in (libjack).
pkg_check_modules(JACK REQUIRED IMPORTED_TARGET jack)
add_library(anc_platform_audio src/audio_stream.cpp src/jack_client.cpp)
add_library(anc::platform_audio ALIAS anc_platform_audio)
target_link_libraries(anc_platform_audio PUBLIC anc::platform anc::engine PRIVATE PkgConfig::PORTAUDIO PkgConfig::JACK anc::options)
