add_executable(hdc-eval
  main.cpp
)
target_include_directories(hdc-eval PRIVATE ${HDC_INCLUDE_DIRS})
target_compile_definitions(hdc-eval PRIVATE
  HDC_EVAL_VERSION="${PROJECT_VERSION}" HDC_GIT_COMMIT="${HDC_GIT_COMMIT}")
target_link_libraries(hdc-eval PRIVATE hdc_io CLI11::CLI11 nlohmann_json::nlohmann_json)
