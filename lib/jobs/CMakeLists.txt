# hdc_jobs: the jobs hdc-eval runs (as COLMAP's controllers/ between exe/ and the libraries):
# one file per job, each a typed options struct in and a typed result out, callable from C++,
# the CLI (cli/ only parses options, shows progress and prints) and the Python module.
add_library(hdc_jobs STATIC
  ablation.cpp
  alignment_run.cpp
  command_line.cpp
  comparison.cpp
  evaluation_methods.cpp
  evaluation_outdir.cpp
  evaluation_report.cpp
  evaluation_run.cpp
  frame_journal.cpp
  info.cpp
  input_changes.cpp
  merge.cpp
  model_bench.cpp
  model_method.cpp
  model_tensor.cpp
  output_folder.cpp
  protocol_effects.cpp
  report_run.cpp
  run_outputs.cpp
  shards.cpp
)
hdc_include_root(hdc_jobs jobs)
hdc_precompile_headers(hdc_jobs base)
target_link_libraries(hdc_jobs
  PUBLIC hdc_core hdc_metrics hdc_runs hdc_io hdc_model hdc_reports hdc_calib opencv_core
         nlohmann_json::nlohmann_json
  PRIVATE OpenSSL::Crypto TBB::tbb)
