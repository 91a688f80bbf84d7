# hdc_runs: the run engine beneath the jobs: the evaluation loop over a dataset (TBB pipeline,
# results in frame order), the methods it runs (predictor.h), the resumable journal, the run
# record (run.json, frame_scores.jsonl), provenance, summary.json and the OUTDIR writers. The
# metrics themselves are lib/metrics'; the jobs that run it and own the output folder are
# lib/jobs'. Its own library so that the reports, which read what it writes, sit on it too.
add_library(hdc_runs STATIC
  evaluation.cpp
  output_writer.cpp
  predictor.cpp
  provenance.cpp
  run_journal.cpp
  run_record.cpp
  summary.cpp
)
hdc_include_root(hdc_runs runs)
hdc_precompile_headers(hdc_runs base)
target_link_libraries(hdc_runs
  PUBLIC hdc_core hdc_io hdc_metrics opencv_core opencv_imgproc nlohmann_json::nlohmann_json
  PRIVATE opencv_photo TBB::tbb)
