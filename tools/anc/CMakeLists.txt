# SPDX-License-Identifier: Apache-2.0
# The `anc` command-line tool: thin subcommands over the libraries. The
# subcommands are one library (anc_cli) so that the tool, its checked build
# (anc_rtcheck) and the tests that drive the live configuration share it
# instead of compiling its sources again.
find_package(CLI11 REQUIRED)
find_package(tomlplusplus REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
add_library(anc_cli STATIC cli.cpp demo.cpp process.cpp experiment.cpp bench.cpp
  devices.cpp live.cpp live_report.cpp identify.cpp plant.cpp live_config.cpp
  node.cpp cluster.cpp keygen.cpp node_common.cpp process_floors.cpp bench_net.cpp room_config.cpp)
target_include_directories(anc_cli PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(anc_cli PUBLIC anc::sim anc::io anc::net anc::audio anc::bench_support CLI11::CLI11
  tomlplusplus::tomlplusplus PRIVATE anc::options nlohmann_json::nlohmann_json)
target_compile_definitions(anc_cli PRIVATE ANC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# anc --version (version.cpp) names the versions of the libraries it links.
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(PkgConfig REQUIRED)
pkg_check_modules(ANC_CLI_LINKED REQUIRED IMPORTED_TARGET sndfile portaudio-2.0 jack)
target_sources(anc_cli PRIVATE version.cpp completion.cpp)
target_link_libraries(anc_cli PRIVATE Eigen3::Eigen PkgConfig::ANC_CLI_LINKED)

add_executable(anc main.cpp)
target_link_libraries(anc PRIVATE anc_cli anc::options)

# Test build of the same tool with allocation/lock counting in the callback.
add_executable(anc_rtcheck rt_check.cpp)
target_link_libraries(anc_rtcheck PRIVATE anc_cli anc::options)
target_link_options(anc_rtcheck PRIVATE -Wl,--wrap=pthread_mutex_lock -Wl,--wrap=pthread_mutex_trylock
  -Wl,--wrap=pthread_cond_wait)
