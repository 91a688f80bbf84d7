hdc_add_gtest(metrics_core_test
  SOURCES frame_metrics_test.cpp protocol_test.cpp accumulator_test.cpp
  LIBS hdc_metrics opencv_imgproc)
