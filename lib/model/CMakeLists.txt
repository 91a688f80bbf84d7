# hdc_model: the CPU inference engine, in three layers (as ggml sits apart from whisper.cpp):
#   lib/model/          the public facade: model.h, tensor.h, precision.h, forward_stats.h,
#                       error.h, weights_file.h (+ buffer_pool.h, memory_plan.h, which they use);
#                       other targets include these as "model/<name>.h";
#   lib/model/engine/   the networks (TDCNet/HDCNet/DFNet) and their layers, "engine/<name>.h";
#   lib/model/kernels/  the compute kernels: oneDNN primitives, one file each, and the
#                       hand-written loops, "kernels/<name>.h"; they know nothing of the engine.
# The engine and kernel headers are on hdc_model's private include path only. Deliberately free
# of OpenCV and of lib/io: images and .npy files are the CLI's business.
add_library(hdc_model STATIC
  buffer_pool.cpp
  forward_stats.cpp
  memory_plan.cpp
  model.cpp
  precision.cpp
  tensor.cpp
  weights_file.cpp
  engine/activations.cpp
  engine/attention.cpp
  engine/batch_norm.cpp
  engine/conv.cpp
  engine/decoder.cpp
  engine/dfnet.cpp
  engine/fusion.cpp
  engine/hdcnet.cpp
  engine/layout.cpp
  engine/linear.cpp
  engine/mamba.cpp
  engine/pass_memory.cpp
  engine/pooling.cpp
  engine/resnet.cpp
  engine/swin.cpp
  engine/swin_window.cpp
  engine/weight_source.cpp
  kernels/attention_kernel.cpp
  kernels/attention_primitive.cpp
  kernels/conv_kernel.cpp
  kernels/deconv_kernel.cpp
  kernels/direct_conv.cpp
  kernels/elementwise.cpp
  kernels/matmul_kernel.cpp
  kernels/onednn_runtime.cpp
  kernels/parallel.cpp
  kernels/small_matmul.cpp
)
# Public: "model/..." (cmake/HdcIncludeRoot.cmake); private: this folder (for "engine/..." and
# "kernels/...").
hdc_include_root(hdc_model model)
hdc_precompile_headers(hdc_model model)
target_include_directories(hdc_model PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(hdc_model
  PUBLIC hdc_core Eigen3::Eigen nlohmann_json::nlohmann_json
  PRIVATE hdc_hdf5 Threads::Threads hdc_dnnl OpenMP::OpenMP_CXX)

# Opt-in: compile the engine for the build machine's CPU. The heavy kernels are oneDNN's, which
# picks AVX2 / AVX-512 / AMX code at run time whatever this says; -march=native only lets the
# compiler vectorise the engine's own loops (and Eigen's products in the Mamba scan) for this
# CPU, and the binary then will not run on CPUs without those instructions, hence off by default.
option(HDC_MODEL_NATIVE "Compile hdc_model with -march=native" OFF)
if(HDC_MODEL_NATIVE)
  target_compile_options(hdc_model PRIVATE -march=native)
endif()
