hdc_add_gtest(hdc_io_tests
  SOURCES npy_test.cpp image_test.cpp dataset_fixture_test.cpp synth_test.cpp
  LIBS hdc_io opencv_imgcodecs opencv_imgproc)
