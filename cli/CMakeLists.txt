add_executable(hdc-eval
  main.cpp
  info_command.cpp
  synth_command.cpp
  align_command.cpp
  bench_command.cpp
  run_model_command.cpp
  report_command.cpp
  evaluate_command.cpp
  evaluation_options.cpp
  dataset_options.cpp
  progress_meter.cpp
  number_options.cpp
  merge_command.cpp
  ablate_command.cpp
  compare_command.cpp
  protocols_command.cpp
)
hdc_include_root(hdc-eval cli PRIVATE)
hdc_precompile_headers(hdc-eval cli)
target_link_libraries(hdc-eval PRIVATE hdc_io CLI11::CLI11 nlohmann_json::nlohmann_json)
target_link_libraries(hdc-eval PRIVATE hdc_model)
target_link_libraries(hdc-eval PRIVATE hdc_reports)
target_link_libraries(hdc-eval PRIVATE TBB::tbb)
target_link_libraries(hdc-eval PRIVATE hdc_metrics hdc_runs)
target_link_libraries(hdc-eval PRIVATE hdc_calib)
target_link_libraries(hdc-eval PRIVATE hdc_jobs)
