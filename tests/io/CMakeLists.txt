# The readers, writers and the command line. No OpenCV codecs here: they pull in GDAL and ~80
# other libraries that each test process would load at start (0.5 s, more under ASan).
hdc_add_gtest(hdc_io_tests
  SOURCES npy_test.cpp dataset_fixture_test.cpp synth_test.cpp bad_input_test.cpp
          cli_test.cpp load_parts_test.cpp hostile_input_test.cpp cli_hostile_test.cpp
          dataset_registry_test.cpp dreds_dataset_test.cpp lsan_suppressions.cpp
  LIBS hdc_io opencv_imgproc nlohmann_json::nlohmann_json)

# The image decoders and writers against OpenCV's codecs, an independent implementation.
hdc_add_gtest(hdc_io_image_tests
  SOURCES image_test.cpp lsan_suppressions.cpp
  LIBS hdc_io opencv_imgcodecs opencv_imgproc)

# The general image codec module, loaded on first use (io/image_codec.h). Links neither
# OpenImageIO nor OpenCV's codecs, so that the test can see when the module comes in.
hdc_add_gtest(hdc_io_codec_tests
  SOURCES image_codec_test.cpp
  LIBS hdc_io opencv_core)

# The fast grey-PNG decoder against OpenImageIO (which io/image.h uses for everything else).
hdc_add_gtest(hdc_io_png_tests
  SOURCES png_gray_test.cpp lsan_suppressions.cpp
  LIBS hdc_io OpenImageIO::OpenImageIO PkgConfig::LIBDEFLATE opencv_imgproc)

# Cross-checks against an independent decoder run by Debian's python3 (OpenCV).
hdc_add_gtest(hdc_io_python_tests
  SOURCES python_crosscheck_test.cpp dreds_python_test.cpp
  LIBS hdc_io nlohmann_json::nlohmann_json
  LABELS python)

# The HDF5 prediction store under hostile conditions and the process-wide HDF5 lock.
hdc_add_gtest(hdc_io_hdf5_tests
  SOURCES hdf5_store_test.cpp lsan_suppressions.cpp
  LIBS hdc_io hdc_hdf5 opencv_core)

# The seeded random mutator over the decoders and metadata readers (budget: HDC_FUZZ_ITERATIONS
# mutants per target, see the file's header).
hdc_add_gtest(hdc_io_fuzz_tests
  SOURCES fuzz_readers_test.cpp lsan_suppressions.cpp
  LIBS hdc_io opencv_core)
