# Google Benchmark suite (built by default, never run by the tests). Run it with scripts/bench.sh, which
# writes docs/PERFORMANCE.md from the JSON.
add_executable(quadtrack_bench bench_main.cpp)
target_link_libraries(quadtrack_bench PRIVATE qt_io benchmark::benchmark)
target_compile_definitions(quadtrack_bench PRIVATE QUADTRACK_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
