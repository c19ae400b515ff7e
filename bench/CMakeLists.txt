# SPDX-License-Identifier: Apache-2.0
# Shared with `anc bench`: set-up, flop count, latency, peak FMA. Built
# whenever the tool or the suite is.
add_library(anc_bench_support STATIC peak_fma.cpp)
add_library(anc::bench_support ALIAS anc_bench_support)
target_include_directories(anc_bench_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(anc_bench_support PUBLIC anc::sim PRIVATE anc::options)

if(NOT ANC_BUILD_BENCH)
  return()
endif()

# Google Benchmark suite. Run it with tools/bench.
find_package(benchmark REQUIRED)
find_path(LIQUID_INCLUDE_DIR liquid/liquid.h)
find_library(LIQUID_LIBRARY liquid)

add_executable(anc_bench bench_main.cpp)
target_link_libraries(anc_bench PRIVATE anc::bench_support anc::options benchmark::benchmark)
if(LIQUID_INCLUDE_DIR AND LIQUID_LIBRARY)
  target_sources(anc_bench PRIVATE peer_liquid.cpp)
  target_include_directories(anc_bench PRIVATE ${LIQUID_INCLUDE_DIR})
  target_link_libraries(anc_bench PRIVATE ${LIQUID_LIBRARY})
  target_compile_definitions(anc_bench PRIVATE ANC_BENCH_LIQUID)
else()
  message(WARNING "liquid-dsp (libliquid-dev) not found: the peer row of the benchmark is left out")
endif()

# tools/test runs only a smoke pass (a few rows, tiny time): no timing is checked.
if(ANC_BUILD_TESTS)
  # Benchmark names end in /min_time:.../real_time: match the prefix, and
  # require the engine row in the output (a filter that matches nothing exits 0).
  add_test(NAME bench_smoke COMMAND anc_bench
    "--benchmark_filter=^BM_Engine<f32>/ref:0/size:0/N:10/B:64/|^BM_Liquid<f32>/size:0/N:10/B:64/"
    --benchmark_min_time=0.001)
  set_tests_properties(bench_smoke PROPERTIES PASS_REGULAR_EXPRESSION "BM_Engine<f32>/ref:0/size:0/N:10/B:64/")
endif()
