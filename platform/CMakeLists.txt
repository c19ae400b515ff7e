# anc::platform — the real-time boundary: lock-free SPSC queue, denormal
# control. Knows nothing of DSP maths, files or audio devices.
add_library(anc_platform INTERFACE)
add_library(anc::platform ALIAS anc_platform)
target_include_directories(anc_platform INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(anc_platform INTERFACE anc::dsp)
find_package(Threads REQUIRED)
target_link_libraries(anc_platform INTERFACE Threads::Threads)
