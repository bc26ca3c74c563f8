# fsrl_learning: the core, no Lua, no simulator: learning problems, Sarsa(lambda), the
# environment and task interfaces, the one episode loop and its choosers. Decides through the
# runtime's own feature and Q-value code (fsrl::runtime).
add_library(fsrl_learning STATIC
  src/choosers.cc
  src/environment.cc
  src/episode.cc
  src/metrics.cc
  src/parallel.cc
  src/problem.cc
  src/record.cc
  src/rng.cc
  src/sarsa.cc)
target_include_directories(fsrl_learning PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(fsrl_learning PUBLIC fsrl::runtime PRIVATE fsrl_warnings)
