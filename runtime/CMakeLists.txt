# The deployable runtime: links only HDF5, libsodium (signatures) and libdl.
find_package(PkgConfig REQUIRED)
pkg_check_modules(SODIUM REQUIRED IMPORTED_TARGET libsodium)
find_package(Threads REQUIRED)
add_subdirectory(h5)

# The error vocabulary (fsrl/error.h) for parts that do not link the runtime: header-only, C++17.
add_library(fsrl_error INTERFACE)
target_include_directories(fsrl_error INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)

add_library(fsrl_runtime SHARED
  src/basis_plugin.cc
  src/c_api.cc
  src/feature_map.cc
  src/h5_lock.cc
  src/untrusted_load.cc
  src/deployer.cc
  src/isolated_check.cc
  src/library_folder.cc
  src/model.cc
  src/model_file.cc
  src/policy.cc
  src/policy_slot.cc
  src/q_kernel.cc
  src/signature.cc
  src/staged_file.cc
  src/text.cc)
add_library(fsrl::runtime ALIAS fsrl_runtime)
target_include_directories(fsrl_runtime PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_include_directories(fsrl_runtime SYSTEM PRIVATE ${HDF5_INCLUDE_DIRS})
target_link_libraries(fsrl_runtime PRIVATE fsrl_h5 ${HDF5_C_LIBRARIES} PkgConfig::SODIUM ${CMAKE_DL_LIBS}
                      Threads::Threads fsrl_warnings)
# Exports only the API marked FSRL_API (fsrl/export.h): hidden by default, and the version
# script keeps the standard library's template instantiations local.
set_target_properties(fsrl_runtime PROPERTIES CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
target_link_options(fsrl_runtime PRIVATE
  -Wl,--version-script=${CMAKE_CURRENT_SOURCE_DIR}/src/exports.map)
set_property(TARGET fsrl_runtime APPEND PROPERTY LINK_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/exports.map)
target_compile_definitions(fsrl_runtime PRIVATE ${HDF5_DEFINITIONS} FSRL_VERSION="${PROJECT_VERSION}")
# Calls inside the library need not go through the PLT: nothing may interpose them.
target_compile_options(fsrl_runtime PRIVATE -fno-semantic-interposition)
# Same bits from every SIMD clone of the Q-value kernel (q_kernel.cc) and on every architecture
# (arm64 has FMA in its base ISA, and GCC contracts a * b + c by default): no floating-point
# contraction anywhere in the runtime (docs/robots.md).
target_compile_options(fsrl_runtime PRIVATE -ffp-contract=off)
set_target_properties(fsrl_runtime PROPERTIES
  OUTPUT_NAME fsrl_runtime EXPORT_NAME runtime VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR})
target_compile_features(fsrl_runtime PUBLIC cxx_std_20)

# The child process of check_isolated(), beside the plugins: lib/fsrl/fsrl-validate.
add_executable(fsrl_validate validator/fsrl_validate.cc)
target_link_libraries(fsrl_validate PRIVATE fsrl_runtime fsrl_warnings)
set_target_properties(fsrl_validate PROPERTIES OUTPUT_NAME fsrl-validate
  RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/${CMAKE_INSTALL_LIBDIR}/fsrl
  INSTALL_RPATH "$ORIGIN/..")
install(TARGETS fsrl_validate RUNTIME DESTINATION ${CMAKE_INSTALL_LIBDIR}/fsrl)

add_subdirectory(model_tools)
add_subdirectory(cli)
add_subdirectory(examples)
if(FSRL_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()

# Install: library, headers, the examples (a project of their own), plugins
# (plugins/CMakeLists.txt), CMake package config.
install(TARGETS fsrl_runtime EXPORT fsrlTargets
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(DIRECTORY include/fsrl DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(DIRECTORY examples/ DESTINATION ${CMAKE_INSTALL_DATADIR}/fsrl/examples)
install(FILES ${PROJECT_SOURCE_DIR}/models/inwalk_kick.h5 DESTINATION ${CMAKE_INSTALL_DATADIR}/fsrl/models)
install(EXPORT fsrlTargets NAMESPACE fsrl:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/fsrl)
include(CMakePackageConfigHelpers)
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/fsrlConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/fsrlConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/fsrl)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/fsrlConfigVersion.cmake
  COMPATIBILITY SameMajorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/fsrlConfig.cmake
  ${CMAKE_CURRENT_BINARY_DIR}/fsrlConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/fsrl)

