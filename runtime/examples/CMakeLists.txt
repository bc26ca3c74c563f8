add_executable(fsrl_example_cpp decide_example.cc)
target_link_libraries(fsrl_example_cpp PRIVATE fsrl::runtime fsrl_warnings)
add_executable(fsrl_example_c decide_example.c)
target_link_libraries(fsrl_example_c PRIVATE fsrl::runtime fsrl_warnings)
