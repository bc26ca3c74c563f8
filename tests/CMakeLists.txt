include(GoogleTest)

# Deliberately broken plugins, one per violated rule, plus one good control built the same way.
set(FSRL_TEST_PLUGIN_DIR ${CMAKE_BINARY_DIR}/tests/plugins)
set(bad_variants GOOD RADIUS_ZERO RADIUS_NEGATIVE RADIUS_ABSURD NAN INF CENTRE OUTSIDE ASYMMETRIC
    EVALUATE_FAILS STRUCT_SIZE ABI_MAJOR NAME NULL_EVALUATE NO_ENTRY NULL_DESCRIPTOR CRASH HANG ABORT
    EXIT0_CTOR EXIT0_EVALUATE FORK_CTOR PRINT_INVALID NARROW_CRASH FUTURE_MINOR)
set(test_plugins)
foreach(variant ${bad_variants})
  string(TOLOWER ${variant} lower)
  add_library(test_plugin_${lower} MODULE plugins/bad_plugin.c)
  target_include_directories(test_plugin_${lower} PRIVATE ${PROJECT_SOURCE_DIR}/runtime/include)
  target_compile_definitions(test_plugin_${lower} PRIVATE BAD_${variant} BAD_KERNEL_NAME="${lower}")
  target_link_libraries(test_plugin_${lower} PRIVATE m)
  # Stand-ins for foreign binaries: never instrumented, so a crash is a real crash.
  target_compile_options(test_plugin_${lower} PRIVATE -fno-sanitize=all)
  target_link_options(test_plugin_${lower} PRIVATE -fno-sanitize=all)
  set_target_properties(test_plugin_${lower} PROPERTIES PREFIX "lib" OUTPUT_NAME bad_${lower}
    C_VISIBILITY_PRESET hidden LIBRARY_OUTPUT_DIRECTORY ${FSRL_TEST_PLUGIN_DIR})
  list(APPEND test_plugins test_plugin_${lower})
endforeach()

add_library(fsrl_test_util STATIC runtime/test_util.cc)
target_include_directories(fsrl_test_util PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/runtime)
target_include_directories(fsrl_test_util SYSTEM PUBLIC ${HDF5_INCLUDE_DIRS})
target_link_libraries(fsrl_test_util PUBLIC fsrl::runtime fsrl_model_tools GTest::gtest GTest::gmock
                      ${HDF5_C_LIBRARIES} fsrl_warnings)
target_compile_definitions(fsrl_test_util PUBLIC
  FSRL_TEST_PLUGIN_DIR="${FSRL_TEST_PLUGIN_DIR}"
  FSRL_BUILD_PLUGIN_DIR="${FSRL_PLUGIN_BUILD_DIR}"
  FSRL_CLI="$<TARGET_FILE:fsrl_runtime_cli>"
  FSRL_EXAMPLE_C="$<TARGET_FILE:fsrl_example_c>"
  FSRL_EXAMPLE_CPP="$<TARGET_FILE:fsrl_example_cpp>")
add_dependencies(fsrl_test_util ${test_plugins} fsrl_plugins fsrl_validate)

add_executable(fsrl_runtime_tests
  runtime/basis_plugin_test.cc
  runtime/c_api_test.cc
  runtime/cli_test.cc
  runtime/deploy_race_test.cc
  runtime/deploy_test.cc
  runtime/feature_map_test.cc
  runtime/model_file_test.cc
  runtime/observes_test.cc
  runtime/policy_test.cc
  runtime/serve_test.cc
  runtime/signature_test.cc
  runtime/hostile_input_test.cc
  runtime/state_line_fuzz_test.cc
  runtime/text_test.cc)
target_link_libraries(fsrl_runtime_tests PRIVATE fsrl_test_util nlohmann_json::nlohmann_json GTest::gtest_main)
target_compile_definitions(fsrl_runtime_tests PRIVATE FSRL_PROJECT_VERSION="${PROJECT_VERSION}")
gtest_discover_tests(fsrl_runtime_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS unit)

# Concurrency: hot-swap under load, the deployer's watcher beside deciding threads. Also built
# under ThreadSanitizer (FSRL_SANITIZE=thread).
add_executable(fsrl_concurrency_tests runtime/deployer_test.cc runtime/policy_slot_test.cc)
target_link_libraries(fsrl_concurrency_tests PRIVATE fsrl_test_util GTest::gtest_main)
gtest_discover_tests(fsrl_concurrency_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS concurrency)

# Interposes malloc and pthread_mutex_lock, so it is its own executable; sanitizers interpose
# them too, so it is left out of sanitizer builds.
if(NOT FSRL_SANITIZE)
  add_executable(fsrl_decide_alloc_test runtime/decide_alloc_test.cc)
  target_link_libraries(fsrl_decide_alloc_test PRIVATE fsrl_test_util GTest::gtest_main)
  # Under qemu-user the guest's thread also runs the translator, whose own page faults the
  # thread's counters include: the page-fault tests then skip.
  if(CMAKE_CROSSCOMPILING_EMULATOR)
    target_compile_definitions(fsrl_decide_alloc_test PRIVATE FSRL_TESTS_UNDER_EMULATOR=1)
  endif()
  gtest_discover_tests(fsrl_decide_alloc_test DISCOVERY_TIMEOUT 60 PROPERTIES LABELS unit)
endif()

# The runtime library must not depend on Simbody, Lua or MPI (nor the trainer).
add_test(NAME runtime_dependencies
  COMMAND ${CMAKE_COMMAND} -DLIBRARY=$<TARGET_FILE:fsrl_runtime> -DREADELF=${CMAKE_READELF}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/runtime/check_dependencies.cmake)
set_tests_properties(runtime_dependencies PROPERTIES LABELS unit)

# Every file includes only what its layer may see (tests/layers.cmake), and the check itself
# finds planted violations.
add_test(NAME layer_includes COMMAND ${CMAKE_COMMAND} -DROOT=${PROJECT_SOURCE_DIR} -P ${CMAKE_CURRENT_SOURCE_DIR}/layers.cmake)
add_test(NAME layer_includes_self_test
  COMMAND ${CMAKE_COMMAND} -DSELF_TEST=${CMAKE_CURRENT_BINARY_DIR}/layers_self_test -P ${CMAKE_CURRENT_SOURCE_DIR}/layers.cmake)
set_tests_properties(layer_includes layer_includes_self_test PROPERTIES LABELS unit)

# The runtime library exports its documented API and nothing else.
add_test(NAME runtime_exported_symbols
  COMMAND ${CMAKE_COMMAND} -DLIBRARY=$<TARGET_FILE:fsrl_runtime> -DNM=${CMAKE_NM}
          -DHEADER=${PROJECT_SOURCE_DIR}/runtime/include/fsrl/fsrl.h
          -P ${CMAKE_CURRENT_SOURCE_DIR}/runtime/exported_symbols.cmake)
set_tests_properties(runtime_exported_symbols PROPERTIES LABELS unit)

# A reader with only h5py and numpy computes the runtime's Q-values from docs/model-format.md.
find_program(FSRL_SYSTEM_PYTHON python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(FSRL_SYSTEM_PYTHON)
  add_test(NAME model_format_reference_reader
    COMMAND ${FSRL_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/runtime/reference_reader.py
            --cli $<TARGET_FILE:fsrl_runtime_cli> --workdir ${CMAKE_CURRENT_BINARY_DIR}/reader)
  set_tests_properties(model_format_reference_reader PROPERTIES LABELS unit
    ENVIRONMENT "FSRL_PLUGIN_PATH=${FSRL_PLUGIN_BUILD_DIR}")
endif()

# Hostile model files: a generated corpus of 50+ malformed files, each refused with its message.
add_executable(fsrl_hostile_corpus_tests runtime/hostile_corpus_test.cc)
target_link_libraries(fsrl_hostile_corpus_tests PRIVATE fsrl_test_util nlohmann_json::nlohmann_json
                      GTest::gtest_main)
if(FSRL_SYSTEM_PYTHON)
  add_test(NAME hostile_model_corpus
    COMMAND sh -c "\"$1\" \"$2\" --cli \"$3\" --out \"$4\" && FSRL_CORPUS_MANIFEST=\"$4/manifest.json\" \"$5\""
            sh ${FSRL_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/runtime/make_hostile_corpus.py
            $<TARGET_FILE:fsrl_runtime_cli> ${CMAKE_CURRENT_BINARY_DIR}/hostile_corpus
            $<TARGET_FILE:fsrl_hostile_corpus_tests>)
  set_tests_properties(hostile_model_corpus PROPERTIES LABELS "unit;hostile"
    ENVIRONMENT "FSRL_PLUGIN_PATH=${FSRL_PLUGIN_BUILD_DIR}")
endif()

# The HDF Group's CVE corpus (tests/data/cve_hdf5) through every default load entry point.
add_executable(fsrl_cve_corpus_tests runtime/cve_corpus_test.cc)
target_link_libraries(fsrl_cve_corpus_tests PRIVATE fsrl_test_util GTest::gtest_main)
target_compile_definitions(fsrl_cve_corpus_tests PRIVATE
  FSRL_CVE_CORPUS_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data/cve_hdf5"
  FSRL_RUNTIME_CLI="$<TARGET_FILE:fsrl_runtime_cli>")
add_dependencies(fsrl_cve_corpus_tests fsrl_runtime_cli)
gtest_discover_tests(fsrl_cve_corpus_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS "unit;hostile")

# cmake --install into a fresh prefix, then everything from the prefix alone: the examples as a
# project of their own (find_package(fsrl)), the robot loop's swap, the commands, the man pages,
# a tiny run from an installed scenario, Python (tests/install/run_install_test.cmake).
add_test(NAME install_and_find_package
  COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${CMAKE_BINARY_DIR}
          -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/install_work
          -DTOOLCHAIN=${CMAKE_TOOLCHAIN_FILE} -DMAN_PAGES=${FSRL_MAN_PAGES} -DRUNTIME_ONLY=${FSRL_RUNTIME_ONLY}
          "-DPYTHON=$<$<BOOL:${FSRL_PYTHON}>:${FSRL_PYTHON_EXECUTABLE}>"
          "-DPYTHON_SITE=$<$<BOOL:${FSRL_PYTHON}>:${FSRL_PYTHON_INSTALL_DIR}>"
          -P ${CMAKE_CURRENT_SOURCE_DIR}/install/run_install_test.cmake)
set_tests_properties(install_and_find_package PROPERTIES LABELS install)

if(FSRL_RUNTIME_ONLY)
  # A cross build: decisions bit for bit against an x86-64 build's (docs/robots.md).
  if(FSRL_REFERENCE_CLI)
    add_test(NAME decisions_match_reference
      COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/cross/compare_decisions.sh ${FSRL_REFERENCE_CLI}
              $<TARGET_FILE:fsrl_runtime_cli> ${PROJECT_SOURCE_DIR}/models/inwalk_kick.h5
              ${CMAKE_CURRENT_BINARY_DIR}/decisions)
    set_tests_properties(decisions_match_reference PROPERTIES LABELS "unit;cross")
  endif()
  return()
endif()

# The simulator.
add_executable(fsrl_sim_tests sim/carpet_motion_test.cc sim/kick_sweep_test.cc sim/leg_kinematics_test.cc sim/replay_test.cc
               sim/top_down_svg_test.cc sim/walk_engine_test.cc sim/world_test.cc)
target_link_libraries(fsrl_sim_tests PRIVATE fsrl_sim GTest::gtest GTest::gmock GTest::gtest_main
                      ZLIB::ZLIB nlohmann_json::nlohmann_json fsrl_warnings)
gtest_discover_tests(fsrl_sim_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS unit)

# fsrl-sim names the line of a commands file whose value overflows in SI units.
add_test(NAME sim_cli_names_an_overflowing_command
  COMMAND fsrl_sim_cli episode --commands ${CMAKE_CURRENT_SOURCE_DIR}/sim/commands_out_of_range.txt
          --svg ${CMAKE_CURRENT_BINARY_DIR}/never_written.svg)
set_tests_properties(sim_cli_names_an_overflowing_command PROPERTIES LABELS unit
  PASS_REGULAR_EXPRESSION "commands_out_of_range.txt:3: vtheta 1e\\+308 deg/s is out of range")

# Every command says the project's version.
foreach(command fsrl_runtime_cli fsrl_train_cli fsrl_sim_cli)
  add_test(NAME ${command}_version COMMAND ${command} --version)
  set_tests_properties(${command}_version PROPERTIES LABELS unit
    PASS_REGULAR_EXPRESSION "^fsrl-(runtime|train|sim) ${PROJECT_VERSION}\n$")
endforeach()

# The pictures agree with the numbers printed beside them (fsrl-sim, evaluate), and a gallery
# of 12 episodes stays under 300 KB.
if(FSRL_SYSTEM_PYTHON)
  add_test(NAME pictures_tell_the_truth
    COMMAND ${FSRL_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/sim/pictures_tell_the_truth.py
            --sim $<TARGET_FILE:fsrl_sim_cli> --train $<TARGET_FILE:fsrl_train_cli>
            --model ${PROJECT_SOURCE_DIR}/models/inwalk_kick.h5
            --scenario ${PROJECT_SOURCE_DIR}/scripts/inwalk_kick_sharp.lua
            --work ${CMAKE_CURRENT_BINARY_DIR}/pictures)
  set_tests_properties(pictures_tell_the_truth PROPERTIES LABELS unit
    ENVIRONMENT "FSRL_PLUGIN_PATH=${FSRL_PLUGIN_BUILD_DIR}")
  # The 3-D replays in headless Chromium, offline: no console error, no network request, the
  # simulator's samples to float32, the ball drawn against the kicking foot, their sizes.
  add_test(NAME replay_in_browser
    COMMAND ${FSRL_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/sim/replay_in_browser.py
            --sim $<TARGET_FILE:fsrl_sim_cli> --train $<TARGET_FILE:fsrl_train_cli>
            --model ${PROJECT_SOURCE_DIR}/models/inwalk_kick.h5
            --scenario ${PROJECT_SOURCE_DIR}/scripts/inwalk_kick_sharp.lua
            --work ${CMAKE_CURRENT_BINARY_DIR}/replays)
  set_tests_properties(replay_in_browser PROPERTIES LABELS browser TIMEOUT 300
    ENVIRONMENT "FSRL_PLUGIN_PATH=${FSRL_PLUGIN_BUILD_DIR}")
endif()

# Full integration as the reference for the fast path: slow, so not run in sanitizer builds.
add_executable(fsrl_sim_fast_path_test sim/fast_path_test.cc)
target_link_libraries(fsrl_sim_fast_path_test PRIVATE fsrl_sim GTest::gtest GTest::gtest_main
                      fsrl_warnings)
gtest_discover_tests(fsrl_sim_fast_path_test DISCOVERY_TIMEOUT 60 PROPERTIES LABELS slow)

# The trainer: the Lua sandbox, scenarios, learning, runs.
# The trainer's Lua-free core and the built-in environments: built without Lua's headers or
# library, so a dependency on Lua fails to compile or link here.
add_executable(fsrl_learning_tests trainer/choosers_test.cc trainer/environment_test.cc
               trainer/episode_test.cc trainer/kick_environment_test.cc trainer/kick_metrics_test.cc
               trainer/kick_oracle_test.cc trainer/parallel_test.cc trainer/problem_test.cc
               trainer/mountain_car_3d_test.cc trainer/point_field_test.cc trainer/record_test.cc trainer/rng_test.cc
               trainer/sarsa_test.cc)
target_link_libraries(fsrl_learning_tests PRIVATE fsrl_learning
                      "$<LINK_LIBRARY:WHOLE_ARCHIVE,fsrl_environments>" fsrl_test_util GTest::gtest_main)
gtest_discover_tests(fsrl_learning_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS unit)
add_test(NAME learning_core_needs_no_lua
  COMMAND ${CMAKE_COMMAND} -DARCHIVES=$<TARGET_FILE:fsrl_learning>;$<TARGET_FILE:fsrl_environments>
          -P ${CMAKE_CURRENT_SOURCE_DIR}/trainer/check_no_lua.cmake)
set_tests_properties(learning_core_needs_no_lua PROPERTIES LABELS unit)

add_executable(fsrl_trainer_tests trainer/checkpoint_test.cc trainer/curves_test.cc
               trainer/evaluate_test.cc trainer/lua_patterns_test.cc trainer/lua_sandbox_attack_test.cc
               trainer/lua_sandbox_test.cc trainer/lua_table_test.cc trainer/scenario_declarations_test.cc
               trainer/scenario_metrics_test.cc trainer/scenario_noise_test.cc trainer/scenario_optional_functions_test.cc trainer/scenario_stepper_test.cc trainer/shipped_scenarios_test.cc trainer/soccer_field_test.cc trainer/scenario_test.cc trainer/train_cli_test.cc trainer/training_run_test.cc
               trainer/trial_test.cc trainer/walk_to_pose_test.cc)
target_link_libraries(fsrl_trainer_tests PRIVATE fsrl_run fsrl_test_util GTest::gtest_main)
target_compile_definitions(fsrl_trainer_tests PRIVATE FSRL_SCRIPTS_DIR="${PROJECT_SOURCE_DIR}/scripts"
                           FSRL_TRAIN_CLI="$<TARGET_FILE:fsrl_train_cli>")
add_dependencies(fsrl_trainer_tests fsrl_train_cli)
gtest_discover_tests(fsrl_trainer_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS unit)
# The fast path over whole dribbles against full integration (seconds each): slow.
add_executable(fsrl_dribble_fast_path_test trainer/dribble_fast_path_test.cc)
target_link_libraries(fsrl_dribble_fast_path_test PRIVATE fsrl_run GTest::gtest_main)
target_compile_definitions(fsrl_dribble_fast_path_test PRIVATE FSRL_SCRIPTS_DIR="${PROJECT_SOURCE_DIR}/scripts")
gtest_discover_tests(fsrl_dribble_fast_path_test DISCOVERY_TIMEOUT 60 PROPERTIES LABELS slow)

# fsrl-train under mpirun (FSRL_MPI): the ranks' messages, and whole runs on localhost against
# one process's outputs. Not in sanitizer builds (Open MPI's own allocations).
if(FSRL_MPI AND NOT FSRL_SANITIZE)
  add_executable(fsrl_mpi_tests trainer/trial_messages_test.cc trainer/mpi_run_test.cc)
  target_link_libraries(fsrl_mpi_tests PRIVATE fsrl_trainer_mpi fsrl_test_util GTest::gtest_main)
  target_compile_definitions(fsrl_mpi_tests PRIVATE FSRL_SCRIPTS_DIR="${PROJECT_SOURCE_DIR}/scripts"
                             FSRL_TRAIN_CLI="$<TARGET_FILE:fsrl_train_cli>")
  add_dependencies(fsrl_mpi_tests fsrl_train_cli)
  gtest_discover_tests(fsrl_mpi_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS "unit;mpi")
endif()

# The Python module (python/, FSRL_PYTHON) under Debian's pytest: decisions against the C++
# runtime's, errors, what a model holds; training runs against fsrl-train's.
if(FSRL_PYTHON)
  add_test(NAME python_policy
    COMMAND ${FSRL_PYTHON_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/python)
  set_tests_properties(python_policy PROPERTIES LABELS unit ENVIRONMENT
    "PYTHONPATH=${CMAKE_BINARY_DIR}/python;FSRL_CVE_CORPUS=${CMAKE_CURRENT_SOURCE_DIR}/data/cve_hdf5;FSRL_RUNTIME_CLI=$<TARGET_FILE:fsrl_runtime_cli>;FSRL_MODEL=${PROJECT_SOURCE_DIR}/models/inwalk_kick.h5;FSRL_TRAIN_CLI=$<TARGET_FILE:fsrl_train_cli>;FSRL_SCRIPTS=${PROJECT_SOURCE_DIR}/scripts")
endif()

# The Lua sandbox under generated attack scripts, each in a forked child (also under ASan and
# UBSan in .ci/run). Longer on demand: fsrl_lua_fuzz --seconds 3600 --seed 2 --out DIR.
set(FSRL_LUA_FUZZ_SECONDS 30 CACHE STRING "How long the Lua sandbox fuzz test runs")
add_executable(fsrl_lua_fuzz trainer/lua_fuzz.cc)
target_link_libraries(fsrl_lua_fuzz PRIVATE fsrl_run fsrl_warnings)
add_test(NAME lua_sandbox_fuzz
  COMMAND fsrl_lua_fuzz --seconds ${FSRL_LUA_FUZZ_SECONDS} --seed 1 --out ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties(lua_sandbox_fuzz PROPERTIES LABELS "unit;sandbox"
  TIMEOUT 600)
