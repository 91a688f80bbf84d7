# Layer-level checks against hand-computed values, loader errors, and HDCNet parity on the
# committed reduced-width goldens (no python: these also run under the sanitizers).
hdc_add_gtest(hdc_model_tests
  SOURCES layers_test.cpp swin_window_test.cpp mamba_test.cpp weights_test.cpp golden_test.cpp
    runner_test.cpp run_options_test.cpp
  LIBS hdc_model hdf5::hdf5
  PCH test_model)

# Its own program: it replaces operator new to count the allocations of a planned pass.
hdc_add_gtest(hdc_model_memory_plan_tests
  SOURCES memory_plan_test.cpp
  LIBS hdc_model hdf5::hdf5
  PCH test_model)

# Reads oneDNN's verbose trace of a pass (links oneDNN's C API for dnnl_set_verbose).
hdc_add_gtest(hdc_model_weight_transform_tests
  SOURCES weight_transform_test.cpp
  LIBS hdc_model hdf5::hdf5 hdc_dnnl
  PCH test_model)

# Parity with the upstream PyTorch code (converter + runner on the shared fixtures), the
# full-width goldens made at test time, and the run-model command; these drive python/torch.
hdc_add_gtest(hdc_model_python_tests
  SOURCES upstream_parity_test.cpp
  LIBS hdc_model hdc_io
  LABELS python)

# These test the engine's layers and kernels directly: they see lib/model's private include root
# ("engine/...", "kernels/..."), which other targets do not.
foreach(t hdc_model_tests hdc_model_memory_plan_tests hdc_model_weight_transform_tests
    hdc_model_python_tests)
  if(TARGET ${t})  # the sanitizer tree has no python-labelled programs
    target_include_directories(${t} PRIVATE ${CMAKE_SOURCE_DIR}/lib/model)
  endif()
endforeach()
