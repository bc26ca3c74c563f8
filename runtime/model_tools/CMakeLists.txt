# fsrl_model_tools: builders of the paper's layouts and of random models, and what a model holds
# as JSON, for the CLI (make-model, inspect), the Python bindings, the benchmarks and the tests:
# not part of the deployable library.
add_library(fsrl_model_tools STATIC src/model_builder.cc src/model_json.cc)
target_include_directories(fsrl_model_tools PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(fsrl_model_tools PUBLIC fsrl::runtime nlohmann_json::nlohmann_json
                      PRIVATE fsrl_warnings)
