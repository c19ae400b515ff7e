# The `anc` command-line tool: thin subcommands over the libraries.
find_package(CLI11 REQUIRED)
add_executable(anc main.cpp demo.cpp process.cpp)
target_link_libraries(anc PRIVATE anc::engine anc::io anc::options CLI11::CLI11)
target_sources(anc PRIVATE experiment.cpp)
target_compile_definitions(anc PRIVATE ANC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# `anc bench` shares its set-up (bench_setup.hpp, peak_fma.cpp) with the
# benchmark suite in bench/; it needs no Google Benchmark.
target_sources(anc PRIVATE bench.cpp ${PROJECT_SOURCE_DIR}/bench/peak_fma.cpp)
target_include_directories(anc PRIVATE ${PROJECT_SOURCE_DIR}/bench)

# Live subcommands (issue 6): devices, live, identify (PortAudio), plant (JACK,
# through anc::platform_audio).
find_package(tomlplusplus REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
target_sources(anc PRIVATE devices.cpp live.cpp live_report.cpp identify.cpp plant.cpp live_config.cpp)
target_link_libraries(anc PRIVATE anc::platform_audio tomlplusplus::tomlplusplus nlohmann_json::nlohmann_json)
# Test build of the same tool with allocation/lock counting in the callback.
get_target_property(ANC_TOOL_SOURCES anc SOURCES)
add_executable(anc_rtcheck ${ANC_TOOL_SOURCES} rt_check.cpp)
target_link_libraries(anc_rtcheck PRIVATE anc::engine anc::io anc::options CLI11::CLI11 anc::platform_audio
  tomlplusplus::tomlplusplus nlohmann_json::nlohmann_json)
target_link_options(anc_rtcheck PRIVATE -Wl,--wrap=pthread_mutex_lock -Wl,--wrap=pthread_mutex_trylock
  -Wl,--wrap=pthread_cond_wait)
target_include_directories(anc_rtcheck PRIVATE ${PROJECT_SOURCE_DIR}/bench)
target_compile_definitions(anc_rtcheck PRIVATE ANC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
