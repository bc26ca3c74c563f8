# fsrl_scenario: Lua 5.3 scenarios: the sandbox (its limits and watchdog, its safe library) and
# the Lua implementation of a task. Sees the learning core, never an environment or a run.
add_library(fsrl_scenario STATIC
  src/lua_limits.cc
  src/lua_patterns.cc
  src/lua_safe_library.cc
  src/lua_sandbox.cc
  src/lua_table.cc
  src/scenario.cc
  src/scenario_declarations.cc)
target_include_directories(fsrl_scenario PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_include_directories(fsrl_scenario SYSTEM PUBLIC ${LUA_INCLUDE_DIR})
target_link_libraries(fsrl_scenario PUBLIC fsrl_learning ${LUA_LIBRARIES} Threads::Threads
                      PRIVATE fsrl_warnings)
