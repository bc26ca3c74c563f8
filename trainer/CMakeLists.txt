# The trainer: Lua scenarios, the built-in environments, Sarsa(lambda), runs and evaluation.
# Decides through the runtime's own feature and Q-value code (fsrl::runtime).
add_library(fsrl_trainer STATIC
  src/checkpoint.cc
  src/curves.cc
  src/environment.cc
  src/evaluate.cc
  src/kick_environment.cc
  src/kick_metrics.cc
  src/lua_sandbox.cc
  src/lua_table.cc
  src/mountain_car_3d.cc
  src/rng.cc
  src/sarsa.cc
  src/scenario.cc
  src/training_run.cc
  src/trial.cc)
target_include_directories(fsrl_trainer PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
# The runtime's internal HDF5 helpers (runtime/src/h5.h, exported by libfsrl_runtime) write the
# checkpoints and curves with the same strictness and atomicity as model files.
target_include_directories(fsrl_trainer PRIVATE ${PROJECT_SOURCE_DIR}/runtime/src)
target_include_directories(fsrl_trainer SYSTEM PRIVATE ${HDF5_INCLUDE_DIRS})
target_compile_definitions(fsrl_trainer PRIVATE FSRL_VERSION="${PROJECT_VERSION}")
target_include_directories(fsrl_trainer SYSTEM PUBLIC ${LUA_INCLUDE_DIR})
target_link_libraries(fsrl_trainer PUBLIC fsrl::runtime fsrl_sim ${LUA_LIBRARIES} Threads::Threads
                      PRIVATE ${HDF5_C_LIBRARIES} fsrl_warnings)

# fsrl-train: train, evaluate, experiment.
add_executable(fsrl_train_cli cli/main.cc cli/experiments.cc cli/paths.cc cli/progress.cc
               cli/training_ui.cc)
set_target_properties(fsrl_train_cli PROPERTIES OUTPUT_NAME fsrl-train)
target_link_libraries(fsrl_train_cli PRIVATE fsrl_trainer CLI11::CLI11 nlohmann_json::nlohmann_json
                      fsrl_warnings)
target_compile_definitions(fsrl_train_cli PRIVATE
  FSRL_SOURCE_SCRIPTS="${PROJECT_SOURCE_DIR}/scripts"
  FSRL_SOURCE_PLOT="${CMAKE_CURRENT_SOURCE_DIR}/plot_curves.py")
install(TARGETS fsrl_train_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY ${PROJECT_SOURCE_DIR}/scripts/ DESTINATION ${CMAKE_INSTALL_DATADIR}/fsrl/scripts)
install(PROGRAMS plot_curves.py DESTINATION ${CMAKE_INSTALL_DATADIR}/fsrl)

if(FSRL_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
  add_executable(fsrl_bench_scenario bench/scenario_bench.cc)
  target_link_libraries(fsrl_bench_scenario PRIVATE fsrl_trainer benchmark::benchmark fsrl_warnings)
  target_compile_definitions(fsrl_bench_scenario PRIVATE FSRL_SCRIPTS_DIR="${PROJECT_SOURCE_DIR}/scripts")
endif()
