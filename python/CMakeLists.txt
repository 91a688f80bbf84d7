# hdc_eval: the Python module (pybind11; NO_EXTRAS: no LTO, whose GCC 12 link stage warns
# falsely in libstdc++) over lib/io, lib/metrics and lib/model. The build tree
# holds an importable package in build/python/hdc_eval (PYTHONPATH=build/python);
# `cmake --install` copies it into HDC_PYTHON_INSTALL_DIR under the prefix.
pybind11_add_module(hdc_eval_native MODULE NO_EXTRAS
  src/module.cpp
  src/arrays.cpp
  src/errors.cpp
  src/json_values.cpp
  src/protocols.cpp
  src/datasets.cpp
  src/reader_classes.cpp
  src/scoring.cpp
  src/evaluator.cpp
  src/model_runner.cpp
)
hdc_precompile_headers(hdc_eval_native python)
target_link_libraries(hdc_eval_native PRIVATE hdc_io hdc_metrics hdc_runs hdc_model hdc_jobs
  nlohmann_json::nlohmann_json)
set(HDC_PYTHON_PACKAGE_DIR ${CMAKE_CURRENT_BINARY_DIR}/hdc_eval)
set_target_properties(hdc_eval_native PROPERTIES
  OUTPUT_NAME _native
  LIBRARY_OUTPUT_DIRECTORY ${HDC_PYTHON_PACKAGE_DIR})
# The pure-Python part of the package beside the extension, copied again whenever it changes (a
# POST_BUILD step would miss an edit of __init__.py alone).
add_custom_command(OUTPUT ${HDC_PYTHON_PACKAGE_DIR}/__init__.py
  COMMAND ${CMAKE_COMMAND} -E make_directory ${HDC_PYTHON_PACKAGE_DIR}
  COMMAND ${CMAKE_COMMAND} -E copy_if_different
          ${CMAKE_CURRENT_SOURCE_DIR}/hdc_eval/__init__.py ${HDC_PYTHON_PACKAGE_DIR}/__init__.py
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/hdc_eval/__init__.py
  VERBATIM)
add_custom_target(hdc_eval_python_package ALL DEPENDS ${HDC_PYTHON_PACKAGE_DIR}/__init__.py)
add_dependencies(hdc_eval_native hdc_eval_python_package)

# Debian's interpreter finds packages in /usr/local/lib/python3.X/dist-packages (the default
# prefix) and /usr/lib/python3/dist-packages.
set(HDC_PYTHON_INSTALL_DIR
    "lib/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/dist-packages"
    CACHE STRING "Where `cmake --install` puts the hdc_eval package, relative to the prefix")
install(TARGETS hdc_eval_native LIBRARY DESTINATION ${HDC_PYTHON_INSTALL_DIR}/hdc_eval
        COMPONENT python)
# lib/io's image codec module (EXR, JPEG) goes beside the extension, where lib/io looks for it.
install(TARGETS hdc_io_oiio LIBRARY DESTINATION ${HDC_PYTHON_INSTALL_DIR}/hdc_eval
        COMPONENT python)
install(FILES hdc_eval/__init__.py DESTINATION ${HDC_PYTHON_INSTALL_DIR}/hdc_eval
        COMPONENT python)

# The pytest suite (python/tests) against this build's package and hdc-eval. An empty collection
# (pytest's exit status 5) or a missing pytest fails the test like any other error.
if(HDC_BUILD_TESTS)
  add_test(NAME python_module_pytest
           COMMAND ${HDC_PYTHON3} -m pytest ${CMAKE_CURRENT_SOURCE_DIR}/tests -q -rs
                   -p no:cacheprovider)
  set_tests_properties(python_module_pytest PROPERTIES
    LABELS python TIMEOUT 900
    ENVIRONMENT "PYTHONPATH=${CMAKE_CURRENT_BINARY_DIR};HDC_EVAL_EXE=$<TARGET_FILE:hdc-eval>;HDC_SHARED_DIR=${HDC_SHARED_DIR};OMP_NUM_THREADS=1;PYTHONDONTWRITEBYTECODE=1")
endif()
