// hdc-eval: a thin command line over the hdc libraries. Every failure reaches the user as one
// readable line on stderr and a non-zero exit code.
#include <CLI/CLI.hpp>
#include <exception>
#include <iostream>
#if defined(__GLIBC__)
#include <malloc.h>
#endif

#include "cli/commands.h"
#include "core/build_info.h"

int main(int argc, char** argv) {
#if defined(__GLIBC__)
  // This program's choice, not the libraries' (an application embedding them keeps its own malloc
  // settings): blocks of 256 KB and more go to mmap and back to the system when freed. With
  // glibc's sliding threshold they would stay in the heap once freed (a model's plain weights,
  // dropped after packing, and decoded images), +33 MB peak for a TDCNet bench.
  mallopt(M_MMAP_THRESHOLD, 256 * 1024);
  mallopt(M_TRIM_THRESHOLD, 256 * 1024);
#endif
  CLI::App app{
      "hdc-eval: dataset tooling and evaluation for depth completion of transparent objects"};
  app.set_version_flag("--version", std::string(hdc::core::hdc_eval_version()) + " (" +
                                        hdc::core::git_commit() + ")");
  app.require_subcommand(0, 1);

  // Each command module registers itself here (one line per module).
  hdc::cli::add_run_model_command(app);
  hdc::cli::add_report_command(app);
  hdc::cli::add_info_command(app);
  hdc::cli::add_synth_command(app);
  hdc::cli::add_align_command(app);
  hdc::cli::add_bench_command(app);
  hdc::cli::add_merge_command(app);
  hdc::cli::add_ablate_command(app);
  hdc::cli::add_compare_command(app);
  hdc::cli::add_protocols_command(app);
  hdc::cli::add_evaluate_options(app);

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const std::exception& e) {
    std::cerr << "hdc-eval: error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
