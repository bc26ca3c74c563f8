# The trainer, in four libraries with one-way dependencies, one folder each (docs/trainer.md,
# "Layers"); tests/layers.cmake fails the build's tests when a file includes a layer it must not see:
#   learning/      fsrl_learning      the core, no Lua, no simulator
#   environments/  fsrl_environments  the built-in environments (learning, sim)
#   scenario/      fsrl_scenario      Lua scenarios (learning)
#   run/           fsrl_run           trials, checkpoints, curves, evaluation (all three)
# then the command line (cli/) and its MPI runner (mpi/).
add_subdirectory(learning)
add_subdirectory(environments)
add_subdirectory(scenario)
add_subdirectory(run)

# fsrl-train: train, evaluate, experiment.
add_executable(fsrl_train_cli cli/main.cc cli/experiments.cc cli/factorial.cc cli/paths.cc cli/report.cc cli/progress.cc
               cli/training_ui.cc)
set_target_properties(fsrl_train_cli PROPERTIES OUTPUT_NAME fsrl-train)
target_link_libraries(fsrl_train_cli PRIVATE fsrl_run CLI11::CLI11 nlohmann_json::nlohmann_json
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
  target_link_libraries(fsrl_trainer_mpi PUBLIC fsrl_run MPI::MPI_C PRIVATE fsrl_warnings)
  # The C API only: not the deprecated C++ bindings mpi.h would pull in.
  target_compile_definitions(fsrl_trainer_mpi PRIVATE OMPI_SKIP_MPICXX=1 MPICH_SKIP_MPICXX=1)
  target_link_libraries(fsrl_train_cli PRIVATE fsrl_trainer_mpi)
  target_compile_definitions(fsrl_train_cli PRIVATE FSRL_WITH_MPI=1)
endif()
install(TARGETS fsrl_train_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY ${PROJECT_SOURCE_DIR}/scripts/ DESTINATION ${CMAKE_INSTALL_DATADIR}/fsrl/scenarios)
install(PROGRAMS plot_curves.py plot_reliability.py plot_factorial.py greedy_progress.py DESTINATION ${CMAKE_INSTALL_DATADIR}/fsrl)

if(FSRL_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
  add_executable(fsrl_bench_scenario bench/scenario_bench.cc)
  target_link_libraries(fsrl_bench_scenario PRIVATE fsrl_run benchmark::benchmark fsrl_warnings)
  target_compile_definitions(fsrl_bench_scenario PRIVATE FSRL_SCRIPTS_DIR="${PROJECT_SOURCE_DIR}/scripts")
endif()
