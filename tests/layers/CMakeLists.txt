# The dependency graph as the build enforces it (cmake/HdcIncludeRoot.cmake): for each target,
# headers its own sources must see (its library and what it links) and headers of libraries it
# does not link, which must not be found. A leak (say lib/ back on a target's include path) or a
# new link that breaks the layering fails one of these.
function(hdc_include_visibility_test target)
  cmake_parse_arguments(V "" "" "SEES;HIDES" ${ARGN})
  string(REPLACE ";" "|" sees "${V_SEES}")
  string(REPLACE ";" "|" hides "${V_HIDES}")
  add_test(NAME IncludeVisibility.${target}
           COMMAND ${CMAKE_COMMAND} -DCOMPILER=${CMAKE_CXX_COMPILER}
                   "-DINCLUDES=$<JOIN:$<TARGET_PROPERTY:${target},INCLUDE_DIRECTORIES>,|>"
                   "-DSEES=${sees}" "-DHIDES=${hides}"
                   -DWORK=${CMAKE_CURRENT_BINARY_DIR}/${target}
                   -P ${CMAKE_SOURCE_DIR}/cmake/check_include_visibility.cmake)
endfunction()

set(core core/csv.h)
set(io io/dataset.h)
set(metrics metrics/protocol.h)
set(runs runs/summary.h)
set(calib calib/alignment.h)
set(model model/model.h)
set(model_internals engine/conv.h kernels/direct_conv.h)
set(reports reports/eval_run.h)
set(jobs jobs/evaluation_run.h)
set(cli cli/commands.h)
set(support support/test_support.h)

hdc_include_visibility_test(hdc_core SEES ${core}
  HIDES ${io} ${metrics} ${runs} ${calib} ${model} ${model_internals} ${reports} ${jobs} ${cli})
hdc_include_visibility_test(hdc_hdf5 SEES ${core} core/hdf5_handle.h
  HIDES ${io} ${metrics} ${model} ${reports})
hdc_include_visibility_test(hdc_io SEES ${core} ${io}
  HIDES ${metrics} ${calib} ${model} ${model_internals} ${reports} ${jobs} ${cli})
hdc_include_visibility_test(hdc_metrics SEES ${core} ${io} ${metrics}
  HIDES ${runs} ${calib} ${model} ${model_internals} ${reports} ${jobs} ${cli})
hdc_include_visibility_test(hdc_calib SEES ${core} ${io} ${calib}
  HIDES ${metrics} ${model} ${model_internals} ${reports} ${jobs} ${cli})
hdc_include_visibility_test(hdc_model SEES ${core} ${model} ${model_internals}
  HIDES ${io} ${metrics} ${calib} ${reports} ${jobs} ${cli})
hdc_include_visibility_test(hdc_runs SEES ${core} ${io} ${metrics} ${runs}
  HIDES ${calib} ${model} ${model_internals} ${reports} ${jobs} ${cli})
hdc_include_visibility_test(hdc_reports SEES ${core} ${io} ${metrics} ${runs} ${reports}
  HIDES ${calib} ${model} ${model_internals} ${jobs} ${cli})
hdc_include_visibility_test(hdc_jobs SEES ${core} ${io} ${metrics} ${runs} ${calib} ${model} ${reports} ${jobs}
  HIDES ${model_internals} ${cli} ${support})
hdc_include_visibility_test(hdc-eval SEES ${cli} ${jobs} ${model} ${reports}
  HIDES ${model_internals} ${support})
hdc_include_visibility_test(hdc_test_support SEES ${support}
  HIDES ${core} ${io} ${reports})
# A test program sees what its LIBS give it, nothing more.
hdc_include_visibility_test(reports_tests SEES ${support} ${reports} ${metrics} ${runs}
  HIDES ${calib} ${model} ${jobs} ${cli})
if(HDC_PYTHON_MODULE)
  # python/ is added after tests/: the target's properties are read at generate time.
  hdc_include_visibility_test(hdc_eval_native SEES ${io} ${metrics} ${model} ${jobs}
    HIDES ${model_internals} ${cli} ${support})
endif()
