hdc_add_gtest(hdc_io_tests
  SOURCES npy_test.cpp image_test.cpp
  LIBS hdc_io opencv_imgcodecs)
