hdc_add_gtest(hdc_cli_tests
  SOURCES evaluation_report_test.cpp
  LIBS hdc_io)
