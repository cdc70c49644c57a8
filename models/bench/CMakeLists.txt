# Benchmark programs (CAHSOR_BENCH=ON): print figures, assert nothing. See run_side_by_side.sh.
add_executable(bench_models bench_models.cpp)
target_link_libraries(bench_models PRIVATE cahsor_models Threads::Threads)
cahsor_target_warnings(bench_models)
