# One program for the report tests (tables, statistics, error maps, HTML, SVG plots).
hdc_add_gtest(reports_tests
  SOURCES tables_test.cpp statistics_test.cpp error_map_test.cpp html_report_test.cpp
          svg_plot_test.cpp
  LIBS hdc_reports hdc_io opencv_imgproc nlohmann_json::nlohmann_json)
