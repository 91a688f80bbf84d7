include(GoogleTest)

# ../shared (real fixtures, golden outputs) sits beside the checkout in CI and in developer
# sessions; tests that need it skip with a message where it is absent.
set(HDC_SHARED_DIR "${CMAKE_SOURCE_DIR}/../shared" CACHE PATH "Folder with spec/ and fixtures/")

add_library(hdc_test_support STATIC support/test_support.cpp)
hdc_include_root(hdc_test_support support DIR ${CMAKE_CURRENT_SOURCE_DIR}/support)
target_link_libraries(hdc_test_support PUBLIC GTest::gtest)
target_compile_definitions(hdc_test_support PUBLIC
  HDC_SHARED_DIR="${HDC_SHARED_DIR}"
  HDC_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
  HDC_PYTHON3="${HDC_PYTHON3}"
  HDC_EVAL_EXE="$<TARGET_FILE:hdc-eval>")

# hdc_add_gtest(NAME SOURCES a.cpp b.cpp LIBS hdc_io ... [LABELS python]): one GoogleTest
# program, each TEST registered with CTest on its own. GTEST_SKIP() shows as a skip, not a pass.
# Label `python` marks tests that drive Debian's python3/torch; the sanitizer run leaves them out.
function(hdc_add_gtest name)
  cmake_parse_arguments(T "" "" "SOURCES;LIBS;LABELS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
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
