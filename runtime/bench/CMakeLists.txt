find_package(benchmark REQUIRED)
# Eigen: the dense baseline of Table 3, in the benchmark only.
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Threads REQUIRED)
add_executable(fsrl_bench_table3 table3_bench.cc)
target_link_libraries(fsrl_bench_table3 PRIVATE fsrl::runtime fsrl_model_tools benchmark::benchmark Eigen3::Eigen
                      fsrl_warnings)

add_executable(fsrl_bench_swap_latency swap_latency_bench.cc)
target_link_libraries(fsrl_bench_swap_latency PRIVATE fsrl::runtime fsrl_model_tools Threads::Threads fsrl_warnings)

add_executable(fsrl_bench_decide_states decide_states_bench.cc)
target_link_libraries(fsrl_bench_decide_states PRIVATE fsrl::runtime fsrl_warnings)

add_executable(fsrl_bench_cold_decide cold_decide_bench.cc)
target_link_libraries(fsrl_bench_cold_decide PRIVATE fsrl::runtime fsrl_model_tools fsrl_warnings)
