# The simulated world: the walk engine (pure kinematics) and the Simbody world built on it.
# No Lua, no trainer code; of the runtime only its error types (fsrl_error, header-only).
add_library(fsrl_sim STATIC src/carpet_motion.cc src/kick_sweep.cc src/leg_kinematics.cc src/top_down_svg.cc src/walk_engine.cc
            src/ball_contact.cc src/ball_glide.cc src/ball_ode.cc src/walk_motion.cc src/world.cc src/world_assembly.cc)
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
