# One shared library per 1-D basis kernel. Each depends on the ABI header only.
function(fsrl_add_basis_plugin name)
  add_library(fsrl_basis_${name} MODULE ${name}.c)
  target_include_directories(fsrl_basis_${name} PRIVATE ${PROJECT_SOURCE_DIR}/runtime/include)
  target_link_libraries(fsrl_basis_${name} PRIVATE fsrl_warnings m)
  # No fused multiply-add (GCC contracts by default where the ISA has one, e.g. arm64): a
  # kernel's value has the same bits on every architecture (docs/robots.md). No trapping maths:
  # changes no value, and lets the batched loop be vectorised (docs/plugin-abi.md).
  target_compile_options(fsrl_basis_${name} PRIVATE -ffp-contract=off -fno-trapping-math)
  # Strict ISO C11 (no GNU extensions): what a plugin author's compiler is sure to accept.
  set_target_properties(fsrl_basis_${name} PROPERTIES
    C_STANDARD 11 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF
    PREFIX "lib" C_VISIBILITY_PRESET hidden
    LIBRARY_OUTPUT_DIRECTORY ${FSRL_PLUGIN_BUILD_DIR})
  install(TARGETS fsrl_basis_${name} LIBRARY DESTINATION ${FSRL_PLUGIN_SUBDIR})
endfunction()

add_custom_target(fsrl_plugins)
foreach(kernel gaussian gaussian3sigma epanechnikov cosine triangular box)
  fsrl_add_basis_plugin(${kernel})
  add_dependencies(fsrl_plugins fsrl_basis_${kernel})
endforeach()
