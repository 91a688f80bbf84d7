# hdc_metrics: evaluation protocols, per-frame metrics, mergeable aggregation, the evaluation
# loop over a dataset and the OUTDIR writers (see the headers for what each file offers).
add_library(hdc_metrics STATIC
  accumulator.cpp
  boundary_metrics.cpp
  object_geometry.cpp
  scale_shift_alignment.cpp
  surface_normals.cpp
  evaluation.cpp
  extra_metrics.cpp
  frame_metrics.cpp
  frame_results.cpp
  model_input.cpp
  nearest_resize.cpp
  output_writer.cpp
  predictor.cpp
  protocol.cpp
  protocol_rules.cpp
  provenance.cpp
  run_journal.cpp
  run_record.cpp
  scoring_reference.cpp
  summary.cpp
)
hdc_include_root(hdc_metrics metrics)
hdc_precompile_headers(hdc_metrics base)
target_link_libraries(hdc_metrics
  PUBLIC hdc_core hdc_io opencv_core opencv_imgproc nlohmann_json::nlohmann_json
  PRIVATE opencv_photo opencv_flann TBB::tbb)
