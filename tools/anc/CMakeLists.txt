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
