add_library(hdc_io STATIC
  error.cpp
  atomic_file.cpp
  stale_temp_files.cpp
  path_checks.cpp
  input_fingerprint.cpp
  npy.cpp
  image.cpp
  image_codec.cpp
  png_gray.cpp
  png_libpng.cpp
  pixel_pool.cpp
  load_policy.cpp
  dataset.cpp
  dataset_registry.cpp
  dataset_readers.cpp
  transcg_dataset.cpp
  cleargrasp_dataset.cpp
  dreds_dataset.cpp
  synth_renderer.cpp
  synth_transcg_writer.cpp
  synth_cleargrasp_writer.cpp
  synth_dreds_writer.cpp
  prediction_store.cpp
  normals_reader.cpp
)
hdc_include_root(hdc_io io)
hdc_precompile_headers(hdc_io base)
target_link_libraries(hdc_io PUBLIC hdc_core opencv_core opencv_imgproc Eigen3::Eigen
  PRIVATE yaml-cpp nlohmann_json::nlohmann_json hdc_hdf5 TBB::tbb
  PkgConfig::LIBDEFLATE PNG::PNG ${CMAKE_DL_LIBS})

# The general image codec (OpenImageIO: EXR, JPEG and every other format) is a module of its own
# that hdc_io loads on first use (io/image_codec.h): a process that reads only PNGs never maps
# OpenImageIO and the ~200 libraries it pulls in. Built whenever hdc_io is; found beside the
# binary holding hdc_io (an installed Python package) or here in the build tree.
add_library(hdc_io_oiio SHARED oiio_codec_module.cpp)
hdc_include_root(hdc_io_oiio io PRIVATE)
target_link_libraries(hdc_io_oiio PRIVATE OpenImageIO::OpenImageIO)
set_target_properties(hdc_io_oiio PROPERTIES
  LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib/io CXX_VISIBILITY_PRESET hidden)
add_dependencies(hdc_io hdc_io_oiio)
# On the one file that uses it, not the target: a target-wide definition would also be baked
# into hdc_io's precompiled header, which the targets reusing it do not define.
set_source_files_properties(image_codec.cpp PROPERTIES COMPILE_DEFINITIONS
  HDC_IO_CODEC_MODULE_BUILD_PATH="$<TARGET_FILE:hdc_io_oiio>")
# Sanitizer builds link the module into every program, so that it is loaded at start: GCC 12's
# LeakSanitizer crashes at exit ("Tracer caught signal 11") scanning the thread-local storage of
# libraries dlopen'ed later on glibc 2.36 (unallocated DTV slots). The loader then finds the
# module already mapped; the lazy loading itself is tested in the Release tree.
if(HDC_SANITIZE)
  target_link_libraries(hdc_io PUBLIC hdc_io_oiio)
endif()
