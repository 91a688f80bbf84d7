hdc_add_gtest(hdc_io_tests
  SOURCES npy_test.cpp image_test.cpp dataset_fixture_test.cpp synth_test.cpp bad_input_test.cpp
          fuzz_test.cpp cli_test.cpp
  LIBS hdc_io opencv_imgcodecs opencv_imgproc nlohmann_json::nlohmann_json)
