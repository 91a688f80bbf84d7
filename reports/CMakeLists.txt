# hdc_reports: comparison/ablation tables, bootstrap statistics, error-map panels and the
# self-contained report.html, all read from evaluation folders (OUTDIR contract).

# The paper's published numbers live in data/paper_tables.json (the reviewed source of truth);
# they are compiled into the library so an installed hdc-eval needs no data files.
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS
  ${CMAKE_CURRENT_SOURCE_DIR}/data/paper_tables.json)
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/data/paper_tables.json HDC_PAPER_TABLES_JSON)
configure_file(paper_tables_data.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/paper_tables_data.cpp @ONLY)

add_library(hdc_reports STATIC
  atomic_file.cpp
  csv.cpp
  error.cpp
  error_map.cpp
  eval_run.cpp
  html_report.cpp
  metric_set.cpp
  paper_tables.cpp
  report.cpp
  report_plots.cpp
  accounting.cpp
  extra_tables.cpp
  statistics.cpp
  svg_plot.cpp
  table.cpp
  text_encoding.cpp
  ${CMAKE_CURRENT_BINARY_DIR}/paper_tables_data.cpp
)
# Reports read the OUTDIR formats, whose types live in lib/metrics (runs/summary.h,
# runs/provenance.h, metrics/metric_keys.h); its error-map panels take an io::Frame.
hdc_include_root(hdc_reports reports)
hdc_precompile_headers(hdc_reports base)
target_link_libraries(hdc_reports
  PUBLIC hdc_core hdc_metrics hdc_runs hdc_io opencv_core opencv_imgproc nlohmann_json::nlohmann_json)
