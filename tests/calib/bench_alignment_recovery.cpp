// Recovery table of the alignment checks on generated tabletop frames (scene_generator.h):
// recovered / total per injected error kind, false alarms on aligned frames.
//   bench_alignment_recovery [--frames N] [--first K] [--width W --height H]
//                            [--distance MIN MAX] [--elevation MIN MAX] [--noise SIGMA_AT_1M]
//                            [--second-fit-reach M] [--verbose [--reasons]] [--dump DIR]
// The viewpoint and noise options draw scenes other than the default ones (scene_generator.h);
// --second-fit-reach sets DepthAlignmentOptions::second_fit_reach_m (0 = the first fit only).
// Frames are checked in parallel (TBB); the table is printed in frame order.
#include <tbb/parallel_for.h>

#include <chrono>
#include <cstdlib>
#include <iostream>
#include <string>
#include <vector>

#include "calib/alignment_overlay.h"
#include "calib/alignment_report.h"
#include "calib/frame_alignment.h"
#include "recovery.h"
#include "scene_generator.h"

int main(int argc, char** argv) {
  using namespace hdc::calib;
  using namespace hdc::calib::testing;
  int frames = 112, first = 0;
  SceneSpec base;
  AlignmentOptions options;
  bool verbose = false;
  bool reasons = false;  // every frame's reasons, not only those of the frames not recovered
  std::string dump;      // folder for overlay pictures of the frames not recovered
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    auto value = [&]() -> int {
      if (i + 1 >= argc) {
        std::cerr << "bench_alignment_recovery: " << arg << " needs a value\n";
        std::exit(2);
      }
      return std::atoi(argv[++i]);
    };
    auto real = [&]() -> double {
      if (i + 1 >= argc) {
        std::cerr << "bench_alignment_recovery: " << arg << " needs a value\n";
        std::exit(2);
      }
      return std::atof(argv[++i]);
    };
    if (arg == "--frames") {
      frames = value();
    } else if (arg == "--first") {
      first = value();
    } else if (arg == "--width") {
      base.width = value();
    } else if (arg == "--height") {
      base.height = value();
    } else if (arg == "--distance") {
      base.min_distance_m = real();
      base.max_distance_m = real();
    } else if (arg == "--elevation") {
      base.min_elevation_deg = real();
      base.max_elevation_deg = real();
    } else if (arg == "--noise") {
      base.noise_sigma_at_1m = real();
    } else if (arg == "--second-fit-reach") {
      options.depth.second_fit_reach_m = real();
    } else if (arg == "--dump" && i + 1 < argc) {
      dump = argv[++i];
    } else if (arg == "--verbose") {
      verbose = true;
    } else if (arg == "--reasons") {
      reasons = true;
    } else {
      std::cerr << "usage: bench_alignment_recovery [--frames N] [--first K] [--width W "
                   "--height H] [--distance MIN MAX] [--elevation MIN MAX] [--noise SIGMA] "
                   "[--second-fit-reach M] [--verbose [--reasons]] [--dump DIR]\n";
      return 2;
    }
  }
  if (frames < 1 || first < 0 || base.width < 64 || base.height < 64 ||
      !(base.min_distance_m > 0.1 && base.min_distance_m <= base.max_distance_m) ||
      !(base.min_elevation_deg > 5 && base.min_elevation_deg <= base.max_elevation_deg &&
        base.max_elevation_deg <= 90) ||
      !(base.noise_sigma_at_1m >= 0) || !(options.depth.second_fit_reach_m >= 0)) {
    std::cerr << "bench_alignment_recovery: --frames >= 1, --width/--height >= 64, "
                 "0.1 < distance MIN <= MAX, 5 < elevation MIN <= MAX <= 90, noise >= 0, "
                 "second fit reach >= 0\n";
    return 2;
  }
  const auto started = std::chrono::steady_clock::now();
  std::vector<Verdict> verdicts(static_cast<std::size_t>(frames));
  std::vector<std::string> ids(verdicts.size());
  std::vector<std::string> frame_reasons(verdicts.size());
  tbb::parallel_for(0, frames, [&](int i) {
    const SweepCase c = sweep_case(first + i, base);
    const GeneratedFrame g = generate_frame(c.spec, c.injection);
    const FrameAlignment a = check_frame(g.frame, options);
    verdicts[static_cast<std::size_t>(i)] = judge(g, a);
    if (reasons && verdicts[static_cast<std::size_t>(i)].recovered) {
      for (const auto& r : a.reasons)
        frame_reasons[static_cast<std::size_t>(i)] += "      " + r + "\n";
    }
    if (!dump.empty() && !verdicts[static_cast<std::size_t>(i)].recovered) {
      write_overlay_png(dump, g.frame.id, render_alignment_overlay(g.frame, a));
    }
    ids[static_cast<std::size_t>(i)] =
        g.frame.id + " (" + std::to_string(c.spec.opaque_objects) + " opaque)";
  });
  RecoveryTable table;
  for (int i = 0; i < frames; ++i) {
    const Verdict& v = verdicts[static_cast<std::size_t>(i)];
    table.add(sweep_case(first + i, base).injection.kind, v);
    if (verbose || !v.recovered || v.false_alarm || v.rms_raised) {
      std::cout << (v.recovered ? "  ok   " : "  MISS ") << ids[static_cast<std::size_t>(i)] << ": "
                << v.detail << "\n"
                << frame_reasons[static_cast<std::size_t>(i)];
    }
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  std::cout << "\n"
            << frames << " generated frames at " << base.width << "x" << base.height << ", camera "
            << base.min_distance_m << "-" << base.max_distance_m << " m away at "
            << base.min_elevation_deg << "-" << base.max_elevation_deg << " deg, noise "
            << base.noise_sigma_at_1m * 1000 << " mm at 1 m (" << seconds << " s)\n\n"
            << table.text();
  return 0;
}
