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
  solver_options.cpp
  surface_index.cpp
)
hdc_include_root(hdc_calib calib)
target_link_libraries(hdc_calib
  PUBLIC hdc_io Ceres::ceres opencv_core opencv_imgproc
  PRIVATE hdc_core Eigen3::Eigen nlohmann_json::nlohmann_json opencv_flann)
