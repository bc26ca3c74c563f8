# A tiny robot project that uses an installed fsrl through find_package.
cmake_minimum_required(VERSION 3.25)
project(fsrl_consumer LANGUAGES CXX)
find_package(fsrl 0.1 REQUIRED)
add_executable(consumer consumer.cc)
target_link_libraries(consumer PRIVATE fsrl::runtime)
