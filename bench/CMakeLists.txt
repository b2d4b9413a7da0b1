# Benchmarks (issue "Performance"): bench_lpm measures the force kernel, memory, bandwidth and
# relaxation of generated scenes. Never run by the test suite; tools/bench drives it.
add_executable(bench_lpm bench_lpm.cpp)
target_link_libraries(bench_lpm PRIVATE lpm cxxopts::cxxopts lpm_warnings)
# bench_factor: sparse factor sizes and times on laminate-shaped lattices (docs/solvers.md).
add_executable(bench_factor bench_factor.cpp)
target_link_libraries(bench_factor PRIVATE lpm lpm_warnings)
