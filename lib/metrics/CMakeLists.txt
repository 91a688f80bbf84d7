# hdc_metrics: evaluation protocols, per-frame metrics and mergeable aggregation (see the headers
# for what each file offers); the loop that runs them over a dataset is lib/jobs/runs.
add_library(hdc_metrics STATIC
  accumulator.cpp
  boundary_metrics.cpp
  object_geometry.cpp
  scale_shift_alignment.cpp
  surface_normals.cpp
  extra_metrics.cpp
  frame_metrics.cpp
  frame_results.cpp
  model_input.cpp
  nearest_resize.cpp
  protocol.cpp
  protocol_rules.cpp
  scoring_reference.cpp
)
hdc_include_root(hdc_metrics metrics)
hdc_precompile_headers(hdc_metrics base)
target_link_libraries(hdc_metrics
  PUBLIC hdc_core hdc_io opencv_core opencv_imgproc nlohmann_json::nlohmann_json
  PRIVATE opencv_flann)
