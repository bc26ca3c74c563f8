find_package(spdlog REQUIRED)
find_package(Threads REQUIRED)
# fsrl-runtime: inspect, check, decide, make-model, serve. CLI11 and nlohmann_json are header-only and
# used by the command line only, never by the library.
# What a model holds as JSON: shared with the Python bindings (python/).
add_library(fsrl_model_json STATIC model_json.cc)
target_include_directories(fsrl_model_json PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(fsrl_model_json PUBLIC fsrl::runtime nlohmann_json::nlohmann_json PRIVATE fsrl_warnings)
add_executable(fsrl_runtime_cli main.cc cmd_inspect.cc cmd_check.cc cmd_decide.cc
               cmd_make_model.cc cmd_serve.cc cmd_sign.cc plugin_option.cc state_io.cc)
set_target_properties(fsrl_runtime_cli PROPERTIES OUTPUT_NAME fsrl-runtime)
target_link_libraries(fsrl_runtime_cli PRIVATE fsrl::runtime fsrl_model_json fsrl_model_tools CLI11::CLI11
                      nlohmann_json::nlohmann_json spdlog::spdlog Threads::Threads fsrl_warnings)
install(TARGETS fsrl_runtime_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
