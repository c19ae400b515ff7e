# The `anc` command-line tool: thin subcommands over the libraries.
find_package(CLI11 REQUIRED)
add_executable(anc main.cpp demo.cpp process.cpp)
target_link_libraries(anc PRIVATE anc::engine anc::io anc::options CLI11::CLI11)

# Live subcommands (issue 6): devices, live, identify (PortAudio), plant (JACK).
find_package(tomlplusplus REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(JACK REQUIRED IMPORTED_TARGET jack)
target_sources(anc PRIVATE devices.cpp live.cpp identify.cpp plant.cpp live_config.cpp)
target_link_libraries(anc PRIVATE anc::platform_audio tomlplusplus::tomlplusplus PkgConfig::JACK)
# Test build of the same tool with allocation/lock counting in the callback.
get_target_property(ANC_TOOL_SOURCES anc SOURCES)
add_executable(anc_rtcheck ${ANC_TOOL_SOURCES} rt_check.cpp)
target_link_libraries(anc_rtcheck PRIVATE anc::engine anc::io anc::options CLI11::CLI11 anc::platform_audio
  tomlplusplus::tomlplusplus PkgConfig::JACK)
target_link_options(anc_rtcheck PRIVATE -Wl,--wrap=pthread_mutex_lock -Wl,--wrap=pthread_mutex_trylock
  -Wl,--wrap=pthread_cond_wait)
