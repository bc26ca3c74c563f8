# The trainer, in four libraries with one-way dependencies (docs/trainer.md, "Layers"):
#   fsrl_learning      the core, no Lua, no simulator: problems, Sarsa(lambda), the environment
#                      and task interfaces, the one episode loop and its choosers;
#   fsrl_environments  the built-in environments (the kick world of sim/, the 3-D Mountain Car),
#                      registered by name at static initialisation;
#   fsrl_scenario      Lua 5.3 scenarios: the sandbox and the Lua implementation of a task;
#   fsrl_trainer       runs: trials, checkpoints, curves, evaluation; a scenario one step at a
#                      time (scenario_env.h, for Python's KickEnv).
# Decides through the runtime's own feature and Q-value code (fsrl::runtime).
add_library(fsrl_learning STATIC
  src/choosers.cc
  src/environment.cc
  src/episode.cc
  src/parallel.cc
  src/record.cc
  src/rng.cc
  src/sarsa.cc)
target_include_directories(fsrl_learning PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(fsrl_learning PUBLIC fsrl::runtime PRIVATE fsrl_warnings)

add_library(fsrl_environments STATIC
  src/kick_environment.cc
  src/kick_metrics.cc
  src/kick_oracle.cc
  src/mountain_car_3d.cc)
target_link_libraries(fsrl_environments PUBLIC fsrl_learning fsrl_sim PRIVATE fsrl_warnings)

add_library(fsrl_scenario STATIC
  src/lua_sandbox.cc
  src/lua_table.cc
  src/scenario.cc
  src/scenario_declarations.cc)
target_include_directories(fsrl_scenario SYSTEM PUBLIC ${LUA_INCLUDE_DIR})
target_link_libraries(fsrl_scenario PUBLIC fsrl_learning ${LUA_LIBRARIES} Threads::Threads
                      PRIVATE fsrl_warnings)

add_library(fsrl_trainer STATIC
  src/checkpoint.cc
  src/curves.cc
  src/evaluate.cc
  src/scenario_env.cc
  src/training_run.cc
  src/trial.cc)
# The runtime's internal HDF5 helpers (fsrl_h5, runtime/src/h5.h) write the checkpoints and
# curves with the same strictness and atomicity as model files.
target_compile_definitions(fsrl_trainer PRIVATE FSRL_VERSION="${PROJECT_VERSION}")
# Whole archive: nothing references an environment's registration but the registry itself.
target_link_libraries(fsrl_trainer PUBLIC fsrl_scenario "$<LINK_LIBRARY:WHOLE_ARCHIVE,fsrl_environments>"
                      PRIVATE fsrl_h5 fsrl_warnings)

# fsrl-train: train, evaluate, experiment.
add_executable(fsrl_train_cli cli/main.cc cli/experiments.cc cli/paths.cc cli/progress.cc
               cli/training_ui.cc)
set_target_properties(fsrl_train_cli PROPERTIES OUTPUT_NAME fsrl-train)
target_link_libraries(fsrl_train_cli PRIVATE fsrl_trainer CLI11::CLI11 nlohmann_json::nlohmann_json
                      fsrl_warnings)
target_compile_definitions(fsrl_train_cli PRIVATE
  FSRL_SOURCE_SCRIPTS="${PROJECT_SOURCE_DIR}/scripts"
  FSRL_SOURCE_PLOTS="${CMAKE_CURRENT_SOURCE_DIR}")
# MPI, optional: under mpirun, fsrl-train spreads a run's trials over the ranks
# (trainer/mpi/mpi_cluster.h, docs/scale-out.md). On by default where an MPI library is found;
# only fsrl-train links it, never the runtime.
find_package(MPI QUIET COMPONENTS C)
option(FSRL_MPI "Build fsrl-train with MPI: mpirun spreads trials over ranks" ${MPI_C_FOUND})
if(FSRL_MPI)
  find_package(MPI REQUIRED COMPONENTS C)
  add_library(fsrl_trainer_mpi STATIC mpi/mpi_cluster.cc mpi/trial_messages.cc)
  target_include_directories(fsrl_trainer_mpi PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/mpi)
  target_link_libraries(fsrl_trainer_mpi PUBLIC fsrl_trainer MPI::MPI_C PRIVATE fsrl_warnings)
  # The C API only: not the deprecated C++ bindings mpi.h would pull in.
  target_compile_definitions(fsrl_trainer_mpi PRIVATE OMPI_SKIP_MPICXX=1 MPICH_SKIP_MPICXX=1)
  target_link_libraries(fsrl_train_cli PRIVATE fsrl_trainer_mpi)
  target_compile_definitions(fsrl_train_cli PRIVATE FSRL_WITH_MPI=1)
endif()
install(TARGETS fsrl_train_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY ${PROJECT_SOURCE_DIR}/scripts/ DESTINATION ${CMAKE_INSTALL_DATADIR}/fsrl/scripts)
install(PROGRAMS plot_curves.py plot_reliability.py greedy_progress.py DESTINATION ${CMAKE_INSTALL_DATADIR}/fsrl)

if(FSRL_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
  add_executable(fsrl_bench_scenario bench/scenario_bench.cc)
  target_link_libraries(fsrl_bench_scenario PRIVATE fsrl_trainer benchmark::benchmark fsrl_warnings)
  target_compile_definitions(fsrl_bench_scenario PRIVATE FSRL_SCRIPTS_DIR="${PROJECT_SOURCE_DIR}/scripts")
endif()
