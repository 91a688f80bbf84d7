# The job layer called directly (no binary): options validation, results, the files written.
hdc_add_gtest(hdc_jobs_tests
  SOURCES job_fixture.cpp evaluation_run_test.cpp merge_test.cpp ablation_test.cpp
          comparison_test.cpp alignment_run_test.cpp info_test.cpp model_tensor_test.cpp
          run_description_test.cpp evaluation_report_test.cpp
          outdir_reuse_test.cpp output_folder_test.cpp alignment_shards_test.cpp
          protocol_effects_test.cpp model_bench_test.cpp
  LIBS hdc_jobs hdc_io nlohmann_json::nlohmann_json)
