# How the tree builds fast (scripts/compile-profile.py measures it): a fast linker where Debian
# has one, unity batches, and each heavy third-party header parsed once per set of targets.

# --- Linker: mold, else lld, else the toolchain's default (GNU ld). Every test program links
# OpenCV, Ceres, oneDNN and HDF5 statically through the project's libraries; a change to one
# library relinks all of them.
set(HDC_LINKER "auto" CACHE STRING "Linker: auto (mold, lld, default), mold, lld or default")
set_property(CACHE HDC_LINKER PROPERTY STRINGS auto mold lld default)
include(CheckLinkerFlag)
set(_hdc_linkers)
if(HDC_LINKER STREQUAL "auto")
  set(_hdc_linkers mold lld)
elseif(NOT HDC_LINKER STREQUAL "default")
  set(_hdc_linkers ${HDC_LINKER})
endif()
set(HDC_LINKER_USED "default")
foreach(linker IN LISTS _hdc_linkers)
  check_linker_flag(CXX "-fuse-ld=${linker}" HDC_HAS_LINKER_${linker})
  if(HDC_HAS_LINKER_${linker})
    add_link_options(-fuse-ld=${linker})
    set(HDC_LINKER_USED ${linker})
    break()
  endif()
endforeach()
if(NOT HDC_LINKER STREQUAL "auto" AND NOT HDC_LINKER STREQUAL "default"
   AND HDC_LINKER_USED STREQUAL "default")
  message(FATAL_ERROR "HDC_LINKER=${HDC_LINKER}: the compiler cannot link with -fuse-ld=${HDC_LINKER}")
endif()
message(STATUS "hdc-eval: linker ${HDC_LINKER_USED}")

# --- Unity builds: each target's sources compiled in batches of 8 as one unit, so the headers'
# inline code (CLI11, nlohmann/json, OpenCV, GoogleTest) is instantiated and optimised once per
# batch instead of once per file. Off for an edit-compile loop on one file
# (-DHDC_UNITY_BUILD=OFF), where a batch would recompile its seven neighbours.
option(HDC_UNITY_BUILD "Compile each target's sources in batches (CMAKE_UNITY_BUILD)" ON)
if(NOT DEFINED CMAKE_UNITY_BUILD)
  set(CMAKE_UNITY_BUILD ${HDC_UNITY_BUILD})
endif()

# --- Precompiled headers. Almost every unit includes OpenCV's core, nlohmann/json and the same
# standard headers (io::Frame holds cv::Mat; every OUTDIR format is JSON), ~2-3 s of parsing per
# unit before its own code. hdc_precompile_headers(<target> <set>) gives <target> the headers of
# <set>; the first target of a set compiles them, the others reuse its .gch (REUSE_FROM), so each
# set is compiled once per tree. Only third-party and standard headers go in: the project's own
# headers stay as they are, so the include roots (cmake/HdcIncludeRoot.cmake) keep deciding what
# a target can see. A target may take a set only when it links what the set includes.
option(HDC_PRECOMPILED_HEADERS "Precompile the heavy third-party headers" ON)

set(_hdc_pch_std <algorithm> <array> <cmath> <cstddef> <cstdint> <filesystem> <functional>
    <map> <memory> <optional> <set> <sstream> <stdexcept> <string> <string_view> <utility>
    <vector>)
# base: the libraries on top of io (io, metrics, reports, jobs, the CLI).
set(HDC_PCH_base ${_hdc_pch_std} <opencv2/core.hpp> <nlohmann/json.hpp>)
# calib: base and the solver's headers (Ceres, Eigen's dense algebra).
set(HDC_PCH_calib ${HDC_PCH_base} <Eigen/Dense> <ceres/ceres.h>)
# model: no OpenCV (lib/model is deliberately free of it).
set(HDC_PCH_model ${_hdc_pch_std} <nlohmann/json.hpp> <Eigen/Core>)
# cli: base and CLI11.
set(HDC_PCH_cli ${HDC_PCH_base} <CLI/CLI.hpp>)
# python: the pybind11 bindings.
set(HDC_PCH_python ${HDC_PCH_base} <pybind11/pybind11.h> <pybind11/numpy.h> <pybind11/stl.h>)
# The GoogleTest programs: test (those that link io or above), test_model (lib/model's, no
# OpenCV), test_plain (the rest).
set(HDC_PCH_test ${HDC_PCH_base} <gtest/gtest.h>)
set(HDC_PCH_test_model ${HDC_PCH_model} <gtest/gtest.h>)
set(HDC_PCH_test_plain ${_hdc_pch_std} <gtest/gtest.h>)
# A .gch is valid only for units compiled with the same code-generation flags: libraries are
# -fPIC and programs -fPIE, so a set is taken either by libraries or by programs, never both
# (hdc_precompile_headers refuses a mix). CMake compiles every unit that takes a set with
# -Winvalid-pch: a .gch the compiler passes over (parsing the headers instead, silently) is a
# warning, so an error under -Werror.
if(HDC_PRECOMPILED_HEADERS)
  # GCC 12 reports its own std::string false positives in char_traits.h (bugs 105651, 106199:
  # memcpy "exceeds maximum object size", "reading 131 bytes from a region of size 16", "out of
  # the bounds [0, 32]") once libstdc++ comes from a precompiled header, which no longer hides
  # them as system-header warnings; GCC 13 has none of them. As -Wno-restrict above, they would
  # fail -Werror.
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
    add_compile_options(-Wno-stringop-overflow -Wno-stringop-overread -Wno-array-bounds)
  endif()
endif()

function(hdc_precompile_headers target set)
  if(NOT HDC_PRECOMPILED_HEADERS)
    return()
  endif()
  if(NOT DEFINED HDC_PCH_${set})
    message(FATAL_ERROR "hdc_precompile_headers(${target} ${set}): no such set")
  endif()
  get_target_property(type ${target} TYPE)
  if(type STREQUAL "EXECUTABLE")
    set(kind program)
  else()
    set(kind library)
  endif()
  get_property(owner GLOBAL PROPERTY HDC_PCH_OWNER_${set})
  get_property(owner_kind GLOBAL PROPERTY HDC_PCH_KIND_${set})
  if(owner AND NOT owner_kind STREQUAL kind)
    message(FATAL_ERROR "hdc_precompile_headers(${target} ${set}): set ${set} is used by "
                        "${owner_kind} ${owner}; a ${kind} needs a set of its own")
  endif()
  if(owner)
    target_precompile_headers(${target} REUSE_FROM ${owner})
  else()
    target_precompile_headers(${target} PRIVATE ${HDC_PCH_${set}})
    set_property(GLOBAL PROPERTY HDC_PCH_OWNER_${set} ${target})
    set_property(GLOBAL PROPERTY HDC_PCH_KIND_${set} ${kind})
  endif()
endfunction()
