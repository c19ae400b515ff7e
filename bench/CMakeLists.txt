# Google Benchmark suite (performance issue).
find_package(benchmark REQUIRED)
