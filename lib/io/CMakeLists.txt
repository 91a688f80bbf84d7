add_library(hdc_io STATIC
  error.cpp
  atomic_file.cpp
  npy.cpp
  image.cpp
  png_gray.cpp
  pixel_pool.cpp
  load_policy.cpp
  dataset.cpp
  transcg_dataset.cpp
  cleargrasp_dataset.cpp
  synth_renderer.cpp
  synth_transcg_writer.cpp
  synth_cleargrasp_writer.cpp
  prediction_store.cpp
  normals_reader.cpp
)
target_include_directories(hdc_io PUBLIC ${HDC_INCLUDE_DIRS})
target_link_libraries(hdc_io PUBLIC hdc_core opencv_core opencv_imgproc Eigen3::Eigen
  PRIVATE OpenImageIO::OpenImageIO OpenEXR::OpenEXR yaml-cpp nlohmann_json::nlohmann_json hdf5::hdf5 TBB::tbb
  PkgConfig::LIBDEFLATE)
