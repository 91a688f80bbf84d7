# One program for the metrics tests, one for those that drive python3 (label python).
hdc_add_gtest(metrics_tests
  SOURCES frame_metrics_test.cpp protocol_test.cpp accumulator_test.cpp prediction_shape_test.cpp
          prediction_store_test.cpp evaluation_test.cpp run_journal_inputs_test.cpp cli_test.cpp
          geometry_metrics_test.cpp gt_normals_test.cpp extra_metrics_cli_test.cpp
          run_record_dataset_test.cpp
  LIBS hdc_metrics hdc_runs hdc_io opencv_imgproc nlohmann_json::nlohmann_json)
# Against numpy / OpenCV re-implementations of the upstream rules, and the 3D, normal, boundary
# and aligned metrics' parity.
hdc_add_gtest(metrics_python_tests
  SOURCES python_parity_test.cpp geometry_parity_test.cpp
  LIBS hdc_metrics hdc_runs nlohmann_json::nlohmann_json
  LABELS python)

# Throughput benchmark (frames/s on synthetic TransCG data); compare with
# tools/bench_metrics_python.py.
if(HDC_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
  add_executable(bench_metrics bench_metrics.cpp)
  target_link_libraries(bench_metrics PRIVATE hdc_metrics hdc_runs hdc_io benchmark::benchmark)
endif()
