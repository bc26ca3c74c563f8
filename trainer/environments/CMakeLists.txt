# fsrl_environments: the built-in environments (the kick world of sim/, the 3-D Mountain Car, the
# authors' kinematic dribbling world),
# registered by name at static initialisation (fsrl/learning/environment.h).
add_library(fsrl_environments STATIC
  src/kick_environment.cc
  src/kick_metrics.cc
  src/kick_oracle.cc
  src/mountain_car_3d.cc
  src/point_field.cc)
target_include_directories(fsrl_environments PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(fsrl_environments PUBLIC fsrl_learning fsrl_sim PRIVATE fsrl_warnings)
