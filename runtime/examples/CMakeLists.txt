# The runtime's examples: the smallest use (decide_example.*) and a robot's 100 Hz control loop
# with the deployer (robot_loop.*), in C++ and C. Built in the source tree, and on their own
# against an installed fsrl (share/fsrl/examples):
#   cmake -S PREFIX/share/fsrl/examples -B build -DCMAKE_PREFIX_PATH=PREFIX && cmake --build build
cmake_minimum_required(VERSION 3.25)
project(fsrl_examples LANGUAGES C CXX)
if(NOT TARGET fsrl::runtime)
  find_package(fsrl 0.1 REQUIRED)
endif()
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
foreach(example decide_example robot_loop)
  string(REPLACE "decide_example" "example" name ${example})
  add_executable(fsrl_${name}_cpp ${example}.cc)
  add_executable(fsrl_${name}_c ${example}.c)
  foreach(target fsrl_${name}_cpp fsrl_${name}_c)
    target_link_libraries(${target} PRIVATE fsrl::runtime)
    if(TARGET fsrl_warnings)  # in the source tree: its warnings as errors
      target_link_libraries(${target} PRIVATE fsrl_warnings)
    endif()
  endforeach()
endforeach()
