# libFuzzer build (clang only): configure a separate tree with
#   CC=clang CXX=clang++ cmake -S . -B build-fuzz -DFSRL_FUZZ=ON
# The runtime is instrumented for coverage by the top-level flags; the target links libFuzzer.
add_executable(fsrl_fuzz_model_reader model_reader_fuzz.cc)
target_link_libraries(fsrl_fuzz_model_reader PRIVATE fsrl::runtime)
target_link_options(fsrl_fuzz_model_reader PRIVATE -fsanitize=fuzzer)

# A bounded run with triage of every fault found (run_fuzzer.py explains why faults inside
# libhdf5 are expected and what is checked about them).
find_program(FSRL_FUZZ_PYTHON python3 PATHS /usr/bin NO_DEFAULT_PATH REQUIRED)
add_test(NAME fuzz_model_reader
  COMMAND ${FSRL_FUZZ_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/run_fuzzer.py
          --fuzzer $<TARGET_FILE:fsrl_fuzz_model_reader> --cli $<TARGET_FILE:fsrl_runtime_cli>
          --validator $<TARGET_FILE:fsrl_validate> --work ${CMAKE_CURRENT_BINARY_DIR}/work
          --seconds ${FSRL_FUZZ_SECONDS})
set_tests_properties(fuzz_model_reader PROPERTIES LABELS fuzz TIMEOUT 1800
  ENVIRONMENT "FSRL_PLUGIN_PATH=${FSRL_PLUGIN_BUILD_DIR};ASAN_OPTIONS=detect_leaks=1;LSAN_OPTIONS=suppressions=${PROJECT_SOURCE_DIR}/tests/lsan.supp:print_suppressions=0")
