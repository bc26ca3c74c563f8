# The simulated world. The walk engine is pure kinematics; the Simbody world builds on it.
add_library(fsrl_sim STATIC src/walk_engine.cc)
target_include_directories(fsrl_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(fsrl_sim PRIVATE fsrl_warnings)
target_compile_features(fsrl_sim PUBLIC cxx_std_20)
