cmake_minimum_required(VERSION 3.25)
project(hdc-eval VERSION 0.1.0 LANGUAGES CXX C)

# hdc-eval: offline dataset tooling and evaluation for transparent-object depth completion.
# Every dependency comes from Debian 12 packages; nothing is vendored or downloaded.

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(HDC_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(HDC_BUILD_TESTS "Build the test suite" ON)
option(HDC_BUILD_BENCHMARKS "Build the Google Benchmark programs" ON)
option(HDC_WERROR "Treat compiler warnings as errors" OFF)

add_compile_options(-Wall -Wextra)
# GCC 12 reports -Wrestrict false positives inside libstdc++'s char_traits for ordinary
# std::string concatenation at -O2 (GCC bug 105329, fixed in GCC 13); it would fail -Werror.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  add_compile_options(-Wno-restrict)
endif()
if(HDC_WERROR)
  add_compile_options(-Werror)
endif()
if(HDC_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs photo flann)
find_package(OpenImageIO CONFIG REQUIRED)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(PNG REQUIRED)  # PNGs the fast grey decoder declines, with our own error handler
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Ceres REQUIRED)
find_package(nlohmann_json 3.11 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(TBB REQUIRED)
find_package(Threads REQUIRED)
# libdeflate (libdeflate-dev, pkg-config only): fast inflate for the grey PNGs io decodes.
find_package(PkgConfig REQUIRED)
pkg_check_modules(LIBDEFLATE REQUIRED IMPORTED_TARGET libdeflate)
find_package(OpenSSL REQUIRED)  # SHA-256 of weights files (provenance)
# oneDNN (libdnnl-dev): the model runner's convolution/matmul kernels. Found by hand: Debian's
# dnnl-config.cmake insists on OpenCL development files the CPU engine does not need.
find_path(HDC_DNNL_INCLUDE_DIR dnnl.hpp REQUIRED)
find_library(HDC_DNNL_LIBRARY NAMES dnnl REQUIRED)
add_library(hdc_dnnl INTERFACE)
target_include_directories(hdc_dnnl SYSTEM INTERFACE ${HDC_DNNL_INCLUDE_DIR})
target_link_libraries(hdc_dnnl INTERFACE ${HDC_DNNL_LIBRARY})
find_package(OpenMP REQUIRED)  # oneDNN's threading runtime in Debian's build
# Debian's python3 (with python3-torch, python3-numpy, python3-h5py) runs tools/ and the parity
# tests; prefer it over any other python3 on PATH.
find_program(HDC_PYTHON3 NAMES python3 HINTS /usr/bin NO_DEFAULT_PATH)
if(NOT HDC_PYTHON3)
  find_program(HDC_PYTHON3 NAMES python3 REQUIRED)
endif()

# The Python module (python/, pybind11) needs Debian's python3 development files and
# pybind11-dev; without them (or in the sanitizer build, whose module could not be loaded by an
# uninstrumented interpreter) it is left out.
option(HDC_BUILD_PYTHON "Build the hdc_eval Python module when Python 3 and pybind11 are found" ON)
option(HDC_REQUIRE_PYTHON "Fail the configuration when the Python module cannot be built" OFF)
set(HDC_PYTHON_MODULE OFF)
if(HDC_BUILD_PYTHON AND NOT HDC_SANITIZE)
  set(Python3_EXECUTABLE ${HDC_PYTHON3})
  find_package(Python3 COMPONENTS Interpreter Development.Module)
  if(Python3_FOUND)
    find_package(pybind11 CONFIG)
  endif()
  if(Python3_FOUND AND pybind11_FOUND)
    set(HDC_PYTHON_MODULE ON)
    # The static libraries are linked into the extension module (a shared object).
    set(CMAKE_POSITION_INDEPENDENT_CODE ON)
  elseif(HDC_REQUIRE_PYTHON)
    message(FATAL_ERROR "hdc_eval Python module: python3-dev and pybind11-dev are required")
  else()
    message(STATUS "hdc_eval Python module: not built (needs python3-dev and pybind11-dev)")
  endif()
endif()

# Version and commit are baked into every report's provenance.
execute_process(COMMAND git rev-parse --short=12 HEAD
  WORKING_DIRECTORY ${CMAKE_SOURCE_DIR} OUTPUT_VARIABLE HDC_GIT_COMMIT
  OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
if(NOT HDC_GIT_COMMIT)
  set(HDC_GIT_COMMIT "unknown")
endif()

# Libraries include each other as "io/...", "metrics/...", "model/...", "calib/...",
# "reports/...", each visible only to the targets that link it (cmake/HdcIncludeRoot.cmake).
include(cmake/HdcIncludeRoot.cmake)
# Linker choice and precompiled headers (hdc_precompile_headers).
include(cmake/HdcBuildSpeed.cmake)

add_subdirectory(lib/core)
add_subdirectory(lib/io)
add_subdirectory(lib/metrics)
add_subdirectory(lib/calib)
add_subdirectory(lib/model)
# The run engine of lib/jobs, a library of its own beneath the reports (which read its files).
add_subdirectory(lib/jobs/runs)
add_subdirectory(reports)
add_subdirectory(lib/jobs)
add_subdirectory(cli)

if(HDC_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()

# After tests/: its suite uses HDC_SHARED_DIR.
if(HDC_PYTHON_MODULE)
  add_subdirectory(python)
endif()
