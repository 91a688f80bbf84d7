add_library(hdc_io STATIC
  error.cpp
  atomic_file.cpp
  stale_temp_files.cpp
  path_checks.cpp
  input_fingerprint.cpp
  npy.cpp
  image.cpp
  png_gray.cpp
  png_libpng.cpp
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
hdc_include_root(hdc_io io)
target_link_libraries(hdc_io PUBLIC hdc_core opencv_core opencv_imgproc Eigen3::Eigen
  PRIVATE OpenImageIO::OpenImageIO OpenEXR::OpenEXR yaml-cpp nlohmann_json::nlohmann_json hdc_hdf5 TBB::tbb
  PkgConfig::LIBDEFLATE PNG::PNG)
