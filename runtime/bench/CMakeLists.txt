find_package(benchmark REQUIRED)
add_executable(fsrl_bench_table3 table3_bench.cc)
target_link_libraries(fsrl_bench_table3 PRIVATE fsrl::runtime benchmark::benchmark Eigen3::Eigen
                      fsrl_warnings)
