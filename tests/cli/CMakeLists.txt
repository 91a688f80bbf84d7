hdc_add_gtest(hdc_cli_tests
  SOURCES evaluation_report_test.cpp bench_command_test.cpp main_job_test.cpp
  LIBS hdc_io hdc_model nlohmann_json::nlohmann_json)
