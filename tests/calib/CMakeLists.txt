add_library(hdc_calib_test_frames STATIC tabletop_frames.cpp scene_generator.cpp recovery.cpp)
target_include_directories(hdc_calib_test_frames PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(hdc_calib_test_frames PUBLIC hdc_calib hdc_io Eigen3::Eigen)

hdc_add_gtest(calib_depth_alignment_test SOURCES depth_alignment_test.cpp
  LIBS hdc_calib hdc_calib_test_frames)
hdc_add_gtest(calib_local_planes_test SOURCES local_planes_test.cpp LIBS hdc_calib)
hdc_add_gtest(calib_surface_index_test SOURCES surface_index_test.cpp LIBS hdc_calib Eigen3::Eigen)
hdc_add_gtest(calib_depth_units_test SOURCES depth_units_test.cpp
  LIBS hdc_calib hdc_calib_test_frames)
hdc_add_gtest(calib_edge_alignment_test SOURCES edge_alignment_test.cpp
  LIBS hdc_calib hdc_calib_test_frames opencv_imgproc)
hdc_add_gtest(calib_frame_alignment_test SOURCES frame_alignment_test.cpp
  LIBS hdc_calib hdc_calib_test_frames)
hdc_add_gtest(calib_real_frames_test SOURCES real_frames_test.cpp LIBS hdc_calib hdc_io)
hdc_add_gtest(calib_align_command_test SOURCES align_command_test.cpp
  LIBS hdc_calib hdc_io nlohmann_json::nlohmann_json)
hdc_add_gtest(calib_synth_renderer_test SOURCES synth_renderer_test.cpp LIBS hdc_calib hdc_io)
hdc_add_gtest(calib_scene_sweep_test SOURCES scene_sweep_test.cpp
  LIBS hdc_calib hdc_calib_test_frames)

# The recovery table over >= 100 generated frames (the issue note's figures):
#   build/tests/calib/bench_alignment_recovery --frames 112
if(HDC_BUILD_BENCHMARKS)
  add_executable(bench_alignment_recovery bench_alignment_recovery.cpp)
  target_link_libraries(bench_alignment_recovery PRIVATE hdc_calib hdc_calib_test_frames TBB::tbb)
endif()
