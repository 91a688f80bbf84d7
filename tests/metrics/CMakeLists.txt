hdc_add_gtest(metrics_core_test
  SOURCES frame_metrics_test.cpp protocol_test.cpp accumulator_test.cpp prediction_shape_test.cpp
  LIBS hdc_metrics opencv_imgproc)
hdc_add_gtest(metrics_prediction_store_test
  SOURCES prediction_store_test.cpp
  LIBS hdc_io)
hdc_add_gtest(metrics_evaluation_test
  SOURCES evaluation_test.cpp run_journal_inputs_test.cpp
  LIBS hdc_metrics opencv_imgproc)
hdc_add_gtest(metrics_cli_test
  SOURCES cli_test.cpp
  LIBS hdc_io nlohmann_json::nlohmann_json)
hdc_add_gtest(metrics_python_parity_test
  SOURCES python_parity_test.cpp
  LABELS python)

# Throughput benchmark (frames/s on synthetic TransCG data); compare with
# tools/bench_metrics_python.py.
if(HDC_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
  add_executable(bench_metrics bench_metrics.cpp)
  target_link_libraries(bench_metrics PRIVATE hdc_metrics hdc_io benchmark::benchmark)
endif()

# Known answers for the 3D, normal, boundary and aligned metrics (issue 17).
hdc_add_gtest(metrics_geometry_test
  SOURCES geometry_metrics_test.cpp
  LIBS hdc_metrics)
hdc_add_gtest(metrics_gt_normals_test
  SOURCES gt_normals_test.cpp
  LIBS hdc_metrics opencv_imgcodecs)
hdc_add_gtest(metrics_geometry_parity_test
  SOURCES geometry_parity_test.cpp
  LIBS hdc_metrics nlohmann_json::nlohmann_json
  LABELS python)
hdc_add_gtest(metrics_extra_cli_test
  SOURCES extra_metrics_cli_test.cpp
  LIBS hdc_io nlohmann_json::nlohmann_json)
