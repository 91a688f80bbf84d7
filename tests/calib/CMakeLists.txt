add_library(hdc_calib_test_frames STATIC tabletop_frames.cpp scene_generator.cpp recovery.cpp)
target_include_directories(hdc_calib_test_frames PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(hdc_calib_test_frames PUBLIC hdc_calib hdc_io Eigen3::Eigen)
hdc_precompile_headers(hdc_calib_test_frames calib)

# One program (fewer links; its sources compile in unity batches): every calib test.
hdc_add_gtest(calib_tests
  SOURCES depth_alignment_test.cpp local_planes_test.cpp surface_index_test.cpp
          depth_units_test.cpp edge_alignment_test.cpp frame_alignment_test.cpp
          real_frames_test.cpp align_command_test.cpp synth_renderer_test.cpp
          scene_sweep_test.cpp
  LIBS hdc_calib hdc_calib_test_frames hdc_io Eigen3::Eigen opencv_imgproc
       nlohmann_json::nlohmann_json)

# The recovery table over >= 100 generated frames (the issue note's figures):
#   build/tests/calib/bench_alignment_recovery --frames 112
if(HDC_BUILD_BENCHMARKS)
  add_executable(bench_alignment_recovery bench_alignment_recovery.cpp)
  target_link_libraries(bench_alignment_recovery PRIVATE hdc_calib hdc_calib_test_frames TBB::tbb)
endif()
