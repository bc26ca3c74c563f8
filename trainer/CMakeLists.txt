# The trainer: Lua scenarios, the built-in environments, Sarsa(lambda), runs and evaluation.
# Decides through the runtime's own feature and Q-value code (fsrl::runtime).
add_library(fsrl_trainer STATIC
  src/environment.cc
  src/kick_environment.cc
  src/kick_metrics.cc
  src/lua_sandbox.cc
  src/lua_table.cc
  src/mountain_car_3d.cc
  src/rng.cc
  src/sarsa.cc
  src/scenario.cc)
target_include_directories(fsrl_trainer PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_include_directories(fsrl_trainer SYSTEM PUBLIC ${LUA_INCLUDE_DIR})
target_link_libraries(fsrl_trainer PUBLIC fsrl::runtime fsrl_sim ${LUA_LIBRARIES} Threads::Threads
                      PRIVATE fsrl_warnings)
