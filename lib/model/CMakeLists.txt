# hdc_model: the CPU inference engine (tensor, layers, TDCNet/HDCNet/DFNet, HDF5 weights loader).
# Deliberately free of OpenCV and of lib/io: images and .npy files are the CLI's business.
add_library(hdc_model STATIC
  activations.cpp
  attention.cpp
  attention_kernel.cpp
  batch_norm.cpp
  buffer_pool.cpp
  conv.cpp
  decoder.cpp
  dfnet.cpp
  forward_stats.cpp
  fusion.cpp
  hdcnet.cpp
  layout.cpp
  linear.cpp
  memory_plan.cpp
  mamba.cpp
  model.cpp
  onednn.cpp
  parallel.cpp
  pass_memory.cpp
  pooling.cpp
  precision.cpp
  resnet.cpp
  small_matmul.cpp
  swin.cpp
  swin_window.cpp
  tensor.cpp
  weight_source.cpp
  weights_file.cpp
)
target_include_directories(hdc_model PUBLIC ${HDC_INCLUDE_DIRS})
target_link_libraries(hdc_model
  PUBLIC hdc_core Eigen3::Eigen nlohmann_json::nlohmann_json
  PRIVATE hdc_hdf5 Threads::Threads hdc_dnnl OpenMP::OpenMP_CXX)

# Opt-in: compile the engine for the build machine's CPU. Eigen then uses AVX2/AVX-512 in the
# matrix products (measured ~2.3x less CPU time for TDCNet at 240x320); the binary will not run on
# CPUs without those instructions, hence off by default.
option(HDC_MODEL_NATIVE "Compile hdc_model with -march=native" OFF)
if(HDC_MODEL_NATIVE)
  target_compile_options(hdc_model PRIVATE -march=native)
endif()
