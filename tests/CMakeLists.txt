include(GoogleTest)

# ../shared (real fixtures, golden outputs) sits beside the checkout in CI and in developer
# sessions; tests that need it skip with a message where it is absent.
set(HDC_SHARED_DIR "${CMAKE_SOURCE_DIR}/../shared" CACHE PATH "Folder with spec/ and fixtures/")

add_library(hdc_test_support STATIC support/test_support.cpp)
hdc_include_root(hdc_test_support support DIR ${CMAKE_CURRENT_SOURCE_DIR}/support)
target_link_libraries(hdc_test_support PUBLIC GTest::gtest)
# Private: only test_support.cpp reads them (and the test programs share one precompiled header,
# valid only where they all define the same macros).
target_compile_definitions(hdc_test_support PRIVATE
  HDC_SHARED_DIR="${HDC_SHARED_DIR}"
  HDC_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
  HDC_PYTHON3="${HDC_PYTHON3}"
  HDC_EVAL_EXE="$<TARGET_FILE:hdc-eval>")

# hdc_add_gtest(NAME SOURCES a.cpp b.cpp LIBS hdc_io ... [LABELS python] [PCH set]): one
# GoogleTest program, each TEST registered with CTest on its own. GTEST_SKIP() shows as a skip,
# not a pass. Label `python` marks tests that drive Debian's python3/torch; the sanitizer run
# leaves them out, so the sanitizer tree does not build them. PCH: the precompiled-header set
# (cmake/HdcBuildSpeed.cmake), `test` by default (programs that link io or above).
function(hdc_add_gtest name)
  cmake_parse_arguments(T "" "PCH" "SOURCES;LIBS;LABELS" ${ARGN})
  if(HDC_SANITIZE AND "python" IN_LIST T_LABELS)
    return()
  endif()
  if(NOT T_PCH)
    set(T_PCH test)
  endif()
  add_executable(${name} ${T_SOURCES})
  hdc_precompile_headers(${name} ${T_PCH})
  if(HDC_SANITIZE)
    # The test programs' own code is GoogleTest and JSON glue; the time of the sanitizer run is
    # spent in the libraries, which stay -O2. -O1 compiles a test batch ~40% faster under the
    # sanitizers (metrics_tests: 74 s -> 42 s); on the libraries it gains nothing (hdc_calib's
    # Ceres batch: 106 s -> 103 s).
    target_compile_options(${name} PRIVATE -O1)
  endif()
  target_link_libraries(${name} PRIVATE ${T_LIBS} hdc_test_support GTest::gtest_main)
  add_dependencies(${name} hdc-eval)
  gtest_discover_tests(${name}
    DISCOVERY_TIMEOUT 120
    PROPERTIES SKIP_REGULAR_EXPRESSION "\\[  SKIPPED \\]" LABELS "${T_LABELS}")
endfunction()

foreach(dir core io metrics calib model reports jobs cli tools layers)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
