# hdc_calib: camera/depth alignment checks (Ceres); see calib/alignment.h for what it offers.
add_library(hdc_calib STATIC
  check_status.cpp
  depth_units.cpp
  depth_alignment.cpp
  local_planes.cpp
  edge_maps.cpp
  edge_alignment.cpp
  intrinsics_check.cpp
  frame_alignment.cpp
  alignment_overlay.cpp
  alignment_report.cpp
  alignment_json.cpp
  solver_options.cpp
  surface_index.cpp
  depth_fit/camera.cpp
  depth_fit/correspondence.cpp
  depth_fit/cost_comparison.cpp
  depth_fit/depth_level.cpp
  depth_fit/fit.cpp
  depth_fit/observability.cpp
  depth_fit/point_sample.cpp
  depth_fit/pose.cpp
  depth_fit/prepared_frame.cpp
  depth_fit/round.cpp
  depth_fit/second_fit.cpp
)
# Public: "calib/..." (cmake/HdcIncludeRoot.cmake); private: this folder, for "depth_fit/...",
# the depth-to-depth fit's parts behind calib/depth_alignment.h.
hdc_include_root(hdc_calib calib)
hdc_precompile_headers(hdc_calib calib)
target_include_directories(hdc_calib PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(hdc_calib
  PUBLIC hdc_io Ceres::ceres opencv_core opencv_imgproc
  PRIVATE hdc_core Eigen3::Eigen nlohmann_json::nlohmann_json opencv_flann)
