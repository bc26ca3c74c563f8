# fsrl_run: runs: trials, checkpoints, curves, evaluation; a scenario one step at a time
# (scenario_stepper.h, for Python's KickEnv). The built-in environments are linked in whole: nothing
# references an environment's registration but the registry itself.
add_library(fsrl_run STATIC
  src/checkpoint.cc
  src/curves.cc
  src/evaluate.cc
  src/scenario_stepper.cc
  src/training_run.cc
  src/trial.cc)
target_include_directories(fsrl_run PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
# The internal HDF5 helpers (fsrl_h5, runtime/h5/) write the checkpoints and curves with the
# same strictness and atomicity as model files.
target_compile_definitions(fsrl_run PRIVATE FSRL_VERSION="${PROJECT_VERSION}")
target_link_libraries(fsrl_run PUBLIC fsrl_scenario "$<LINK_LIBRARY:WHOLE_ARCHIVE,fsrl_environments>"
                      PRIVATE fsrl_h5 fsrl_warnings)
