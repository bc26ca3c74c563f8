find_package(spdlog REQUIRED)
find_package(Threads REQUIRED)
# fsrl-runtime: inspect, check, decide, make-model, serve. CLI11 and nlohmann_json are header-only and
# used by the command line only, never by the library.
add_executable(fsrl_runtime_cli main.cc cmd_inspect.cc cmd_check.cc cmd_decide.cc
               cmd_make_model.cc cmd_serve.cc cmd_sign.cc plugin_option.cc state_io.cc)
set_target_properties(fsrl_runtime_cli PROPERTIES OUTPUT_NAME fsrl-runtime)
target_link_libraries(fsrl_runtime_cli PRIVATE fsrl::runtime fsrl_model_tools CLI11::CLI11
                      nlohmann_json::nlohmann_json spdlog::spdlog Threads::Threads fsrl_warnings)
install(TARGETS fsrl_runtime_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
