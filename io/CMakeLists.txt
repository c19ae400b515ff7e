# anc::io — files: taps files (and, with the offline issue, sound files and
# configuration). Adapts the outside world to the engine.
add_library(anc_io src/taps_file.cpp)
add_library(anc::io ALIAS anc_io)
target_include_directories(anc_io PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(anc_io PUBLIC anc::engine PRIVATE anc::options)
