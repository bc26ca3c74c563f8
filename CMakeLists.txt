cmake_minimum_required(VERSION 3.25)
project(fsrl VERSION 0.1.0 LANGUAGES C CXX
        DESCRIPTION "Decentralized RL over finite-support basis functions for real-time robot behaviours")

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_C_STANDARD 11)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(FSRL_WERROR "Treat compiler warnings as errors (CI turns this on)" OFF)
option(FSRL_BUILD_TESTS "Build the GoogleTest suite" ON)
option(FSRL_BUILD_BENCHMARKS "Build the Google Benchmark programs" ON)
option(FSRL_FUZZ "Build the libFuzzer targets (clang; instruments everything)" OFF)
set(FSRL_FUZZ_SECONDS 60 CACHE STRING "How long the labelled fuzz test runs")
# Only what runs on a robot: the runtime, the plugins, the runtime's command line and tests. On by
# default when cross-compiling (cmake/toolchains/, docs/robots.md): the trainer stays on workstations.
option(FSRL_RUNTIME_ONLY "Build only the runtime, the plugins and their tests (no Simbody, Lua, trainer)"
       ${CMAKE_CROSSCOMPILING})
set(FSRL_REFERENCE_CLI "" CACHE FILEPATH
    "A cross build's test compares its decisions with this fsrl-runtime's (an x86-64 build's)")
set(FSRL_SANITIZE "" CACHE STRING
    "Build everything with sanitizers: 'thread', or 'address,undefined' (empty: none)")

if(FSRL_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "FSRL_FUZZ needs clang: CC=clang CXX=clang++ cmake ... -DFSRL_FUZZ=ON")
  endif()
  set(FSRL_SANITIZE "address,undefined")
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()
if(FSRL_SANITIZE)
  # GCC's flow analysis under sanitizers reports maybe-uninitialized in libstdc++ (std::regex).
  add_compile_options(-fsanitize=${FSRL_SANITIZE} -fno-omit-frame-pointer -g
                      $<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized>)
  add_link_options(-fsanitize=${FSRL_SANITIZE})
  if(FSRL_SANITIZE MATCHES "undefined")
    add_compile_options(-fno-sanitize-recover=undefined)
  endif()
endif()

include(GNUInstallDirs)
# Installed programs find the installed runtime library.
set(CMAKE_INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")

# Build tree mirrors the install tree: lib/ holds the runtime, lib/fsrl/plugins the kernels,
# so plugin discovery relative to the runtime library works in both.
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/${CMAKE_INSTALL_LIBDIR})
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/${CMAKE_INSTALL_LIBDIR})
set(FSRL_PLUGIN_SUBDIR ${CMAKE_INSTALL_LIBDIR}/fsrl/plugins)
set(FSRL_PLUGIN_BUILD_DIR ${CMAKE_BINARY_DIR}/${FSRL_PLUGIN_SUBDIR})

add_library(fsrl_warnings INTERFACE)
target_compile_options(fsrl_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow -Wconversion
                       -Wno-sign-conversion $<$<BOOL:${FSRL_WERROR}>:-Werror>
                       # GCC 12 reports false positives on std::string concatenation at -O3.
                       $<$<C_COMPILER_ID:GNU>:-Wno-restrict>)

# Dependencies, all from Debian packages (see README).
if(CMAKE_CROSSCOMPILING)
  include(cmake/TargetHDF5.cmake)
else()
  find_package(HDF5 REQUIRED COMPONENTS C)
endif()
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(Threads REQUIRED)
if(NOT FSRL_RUNTIME_ONLY)
  find_package(Lua 5.3 EXACT REQUIRED)
  find_package(Simbody REQUIRED)
  find_package(ZLIB REQUIRED)  # the 3-D replays' frames (sim/)
endif()

add_subdirectory(plugins)
add_subdirectory(runtime)
if(NOT FSRL_RUNTIME_ONLY)
  add_subdirectory(sim)
  add_subdirectory(trainer)
  add_subdirectory(python)
endif()

# Man pages of the three commands from their --help and --version (Debian's help2man), where it
# is found and the commands run here (not in a cross build).
find_program(FSRL_HELP2MAN help2man)
if(FSRL_HELP2MAN AND NOT CMAKE_CROSSCOMPILING AND NOT FSRL_RUNTIME_ONLY)
  set(FSRL_MAN_PAGES ON)
  set(man_pages)
  function(fsrl_man_page target command what)
    set(page ${CMAKE_BINARY_DIR}/man/${command}.1)
    add_custom_command(OUTPUT ${page}
      COMMAND ${CMAKE_COMMAND} -E make_directory ${CMAKE_BINARY_DIR}/man
      COMMAND ${FSRL_HELP2MAN} --no-info --help-option=--help-all --name=${what} --output=${page}
              $<TARGET_FILE:${target}>
      DEPENDS ${target} VERBATIM)
    set(man_pages ${man_pages} ${page} PARENT_SCOPE)
  endfunction()
  fsrl_man_page(fsrl_runtime_cli fsrl-runtime "run fsrl policy models on a robot")
  fsrl_man_page(fsrl_train_cli fsrl-train "train fsrl behaviours from Lua scenarios")
  fsrl_man_page(fsrl_sim_cli fsrl-sim "the fsrl simulated world")
  add_custom_target(fsrl_man_pages ALL DEPENDS ${man_pages})
  install(FILES ${man_pages} DESTINATION ${CMAKE_INSTALL_MANDIR}/man1)
else()
  message(STATUS "fsrl: no man pages (help2man not found, or a cross or runtime-only build)")
  set(FSRL_MAN_PAGES OFF)
endif()

if(FSRL_BUILD_TESTS)
  find_package(GTest REQUIRED)
  enable_testing()
  add_subdirectory(tests)
  if(FSRL_FUZZ)
    add_subdirectory(tests/fuzz)
  endif()
endif()
