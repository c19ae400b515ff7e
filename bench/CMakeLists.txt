# Google Benchmark suite (performance issue).
find_package(benchmark REQUIRED)
# Q15 engine beside f32 (issue 5).
add_executable(q15_bench q15_bench.cpp)
target_link_libraries(q15_bench PRIVATE anc::options anc::engine benchmark::benchmark)
