# fsrl-runtime: inspect, check, decide, make-model. CLI11 and nlohmann_json are header-only and
# used by the command line only, never by the library.
add_executable(fsrl_runtime_cli main.cc cmd_inspect.cc cmd_check.cc cmd_decide.cc
               cmd_make_model.cc plugin_option.cc)
set_target_properties(fsrl_runtime_cli PROPERTIES OUTPUT_NAME fsrl-runtime)
target_link_libraries(fsrl_runtime_cli PRIVATE fsrl::runtime CLI11::CLI11
                      nlohmann_json::nlohmann_json fsrl_warnings)
install(TARGETS fsrl_runtime_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
