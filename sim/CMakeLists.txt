# The simulated world: the walk engine (pure kinematics) and the Simbody world built on it.
# No Lua, no trainer code; of the runtime only its error types (fsrl_error, header-only).
# 3-D replays: the viewer (replay/viewer.js) bundled with Debian's three.js (libjs-three) by
# esbuild, minified and gzip-compressed, and the page template, compiled into the library.
find_program(FSRL_ESBUILD esbuild REQUIRED DOC "esbuild (Debian: esbuild), bundles the replay viewer with three.js")
find_program(FSRL_GZIP gzip REQUIRED)
find_file(FSRL_THREE_MODULE three.module.js PATHS /usr/share/javascript/three/build NO_DEFAULT_PATH REQUIRED
          DOC "three.js as an ES module (Debian: libjs-three)")
get_filename_component(three_root "${FSRL_THREE_MODULE}" DIRECTORY)
get_filename_component(three_root "${three_root}" DIRECTORY)
set(replay_dir ${CMAKE_CURRENT_BINARY_DIR}/replay)
add_custom_command(
  OUTPUT ${replay_dir}/viewer.min.js.gz
  COMMAND ${CMAKE_COMMAND} -E make_directory ${replay_dir}
  COMMAND ${FSRL_ESBUILD} ${CMAKE_CURRENT_SOURCE_DIR}/replay/viewer.js --bundle --minify --format=iife
          --log-level=warning --alias:three=${FSRL_THREE_MODULE}
          --alias:three-orbit-controls=${three_root}/examples/jsm/controls/OrbitControls.js
          --outfile=${replay_dir}/viewer.min.js
  COMMAND ${FSRL_GZIP} -9nf ${replay_dir}/viewer.min.js
  DEPENDS replay/viewer.js ${FSRL_THREE_MODULE}
  COMMENT "Bundling the 3-D replay viewer with three.js (esbuild)")
add_custom_command(
  OUTPUT ${replay_dir}/replay_assets.cc
  COMMAND ${CMAKE_COMMAND} -DOUT=${replay_dir}/replay_assets.cc "-DNAMES=replay_template\;replay_viewer_gz"
          "-DFILES=${CMAKE_CURRENT_SOURCE_DIR}/replay/page.html\;${replay_dir}/viewer.min.js.gz"
          -P ${PROJECT_SOURCE_DIR}/cmake/embed_bytes.cmake
  DEPENDS replay/page.html ${replay_dir}/viewer.min.js.gz ${PROJECT_SOURCE_DIR}/cmake/embed_bytes.cmake)

add_library(fsrl_sim STATIC src/carpet_motion.cc src/kick_sweep.cc src/leg_kinematics.cc src/top_down_svg.cc src/walk_engine.cc
            src/ball_contact.cc src/ball_glide.cc src/ball_ode.cc src/replay.cc src/walk_motion.cc src/world.cc
            src/world_assembly.cc ${replay_dir}/replay_assets.cc)
target_link_libraries(fsrl_sim PRIVATE ZLIB::ZLIB nlohmann_json::nlohmann_json)
target_include_directories(fsrl_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(fsrl_sim PUBLIC fsrl_error)
target_include_directories(fsrl_sim SYSTEM PRIVATE ${Simbody_INCLUDE_DIR})
target_link_libraries(fsrl_sim PRIVATE ${Simbody_LIBRARIES} fsrl_warnings)
# Simbody 3.7's headers predate C++20 (its ID types' operator== becomes ambiguous under the
# rewritten comparisons of C++20): this library is built as C++17; its own headers are C++17.
set_target_properties(fsrl_sim PROPERTIES CXX_STANDARD 17)
target_compile_features(fsrl_sim PUBLIC cxx_std_17)
# GCC 12 with the sanitizers reports -Warray-bounds inside Simbody's Rotation (the strided Row
# view of its 3 x 3 matrix, inlined into the contact force's foot frame): a false positive of
# its object-size analysis on Simbody's header code, so for that one file it is not an error.
set_source_files_properties(src/ball_contact.cc PROPERTIES
                            COMPILE_OPTIONS $<$<CXX_COMPILER_ID:GNU>:-Wno-array-bounds>)

add_executable(fsrl_sim_cli cli/main.cc)
set_target_properties(fsrl_sim_cli PROPERTIES OUTPUT_NAME fsrl-sim CXX_STANDARD 17)
target_link_libraries(fsrl_sim_cli PRIVATE fsrl_sim CLI11::CLI11 fsrl_warnings)
target_compile_definitions(fsrl_sim_cli PRIVATE FSRL_VERSION="${PROJECT_VERSION}")
install(TARGETS fsrl_sim_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

if(FSRL_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
  add_executable(fsrl_bench_sim bench/episode_bench.cc)
  set_target_properties(fsrl_bench_sim PROPERTIES CXX_STANDARD 17)
  target_link_libraries(fsrl_bench_sim PRIVATE fsrl_sim benchmark::benchmark fsrl_warnings)
endif()
