// `hdc-eval info`: opens a dataset, decodes every selected frame and reports per-frame facts
// (size, intrinsics, valid/non-finite depth counts, value ranges) plus a summary.
#include <tbb/parallel_for.h>

#include <cmath>
#include <exception>
#include <iomanip>
#include <iostream>
#include <limits>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>

#include "cli/commands.h"
#include "io/dataset.h"
#include "io/error.h"
#include "io/load_policy.h"

namespace hdc::cli {
namespace {

using nlohmann::json;

struct InfoArgs {
  io::DatasetOptions dataset;
  std::string on_error = "fail";
  std::string format = "text";
};

struct DepthStats {
  long long valid = 0;
  double min = 0, max = 0;
};

// Valid = finite and > 0 (the readers already turned non-finite values into 0).
DepthStats depth_stats(const cv::Mat& depth) {
  DepthStats s;
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (int y = 0; y < depth.rows; ++y) {
    const float* p = depth.ptr<float>(y);
    for (int x = 0; x < depth.cols; ++x)
      if (std::isfinite(p[x]) && p[x] > 0) {
        ++s.valid;
        lo = std::min(lo, static_cast<double>(p[x]));
        hi = std::max(hi, static_cast<double>(p[x]));
      }
  }
  if (s.valid) {
    s.min = lo;
    s.max = hi;
  }
  return s;
}

json frame_facts(const io::Frame& f) {
  const DepthStats raw = depth_stats(f.raw_depth), gt = depth_stats(f.gt_depth);
  auto range = [](const DepthStats& s, bool max) -> json {
    if (!s.valid) return nullptr;
    return max ? s.max : s.min;
  };
  return {{"id", f.id},
          {"camera", f.camera},
          {"scene_type", f.scene_type},
          {"width", f.width()},
          {"height", f.height()},
          {"fx", f.intrinsics.fx},
          {"fy", f.intrinsics.fy},
          {"cx", f.intrinsics.cx},
          {"cy", f.intrinsics.cy},
          {"raw_valid", raw.valid},
          {"raw_nan", f.raw_non_finite},
          {"gt_valid", gt.valid},
          {"gt_nan", f.gt_non_finite},
          {"mask_pixels", cv::countNonZero(f.mask)},
          {"raw_min", range(raw, false)},
          {"raw_max", range(raw, true)},
          {"gt_min", range(gt, false)},
          {"gt_max", range(gt, true)}};
}

std::string number(const json& v, int precision) {
  if (v.is_null()) return "-";
  std::ostringstream out;
  if (v.is_number_float())
    out << std::fixed << std::setprecision(precision) << v.get<double>();
  else
    out << v;
  return out.str();
}

void print_text(const json& report, std::ostream& out) {
  out << "dataset " << report["dataset"].get<std::string>() << " at "
      << report["root"].get<std::string>() << "\n";
  out << std::left << std::setw(52) << "id" << std::right << std::setw(6) << "w" << std::setw(6)
      << "h" << std::setw(9) << "fx" << std::setw(9) << "fy" << std::setw(9) << "cx" << std::setw(9)
      << "cy" << std::setw(9) << "raw_ok" << std::setw(9) << "gt_ok" << std::setw(8) << "gt_nan"
      << std::setw(8) << "mask" << std::setw(8) << "raw_min" << std::setw(8) << "raw_max"
      << std::setw(8) << "gt_min" << std::setw(8) << "gt_max"
      << "\n";
  for (const json& f : report["frames"]) {
    out << std::left << std::setw(52) << f["id"].get<std::string>() << std::right << std::setw(6)
        << number(f["width"], 0) << std::setw(6) << number(f["height"], 0) << std::setw(9)
        << number(f["fx"], 2) << std::setw(9) << number(f["fy"], 2) << std::setw(9)
        << number(f["cx"], 2) << std::setw(9) << number(f["cy"], 2) << std::setw(9)
        << number(f["raw_valid"], 0) << std::setw(9) << number(f["gt_valid"], 0) << std::setw(8)
        << number(f["gt_nan"], 0) << std::setw(8) << number(f["mask_pixels"], 0) << std::setw(8)
        << number(f["raw_min"], 3) << std::setw(8) << number(f["raw_max"], 3) << std::setw(8)
        << number(f["gt_min"], 3) << std::setw(8) << number(f["gt_max"], 3) << "\n";
  }
  for (const json& s : report["skipped"])
    out << "skipped " << s["id"].get<std::string>() << ": " << s["error"].get<std::string>()
        << "\n";
  const json& summary = report["summary"];
  out << "frames: " << summary["frames_indexed"] << " indexed, " << summary["frames_read"]
      << " read, " << summary["skipped"] << " skipped\n";
  for (const char* key : {"by_split", "by_camera", "by_scene_type"}) {
    out << key << ":";
    for (const auto& [name, count] : summary[key].items()) out << " " << name << "=" << count;
    out << "\n";
  }
}

void run_info(const InfoArgs& args) {
  const io::OnError policy = io::parse_on_error(args.on_error);
  const std::unique_ptr<io::Dataset> dataset = io::open_dataset(args.dataset);
  const std::size_t n = dataset->size();
  std::vector<json> facts(n);
  std::vector<std::exception_ptr> errors(n);
  io::SkipLog skips;
  tbb::parallel_for(std::size_t{0}, n, [&](std::size_t i) {
    try {
      const std::optional<io::Frame> frame = io::load_frame(*dataset, i, policy, &skips);
      if (frame) facts[i] = frame_facts(*frame);
    } catch (...) {
      errors[i] = std::current_exception();
    }
  });
  // Report the first failing frame in dataset order, whatever order the threads ran in.
  for (const std::exception_ptr& e : errors)
    if (e) std::rethrow_exception(e);

  json report = {{"dataset", dataset->name()}, {"root", args.dataset.root.string()}};
  report["frames"] = json::array();
  std::map<std::string, int> by_split, by_camera, by_scene_type;
  for (std::size_t i = 0; i < n; ++i) {
    const io::FrameRecord& r = dataset->record(i);
    ++by_split[r.split];
    ++by_camera[r.camera];
    ++by_scene_type[r.scene_type];
    if (!facts[i].is_null()) report["frames"].push_back(std::move(facts[i]));
  }
  report["skipped"] = json::array();
  for (const auto& entry : skips.entries())
    report["skipped"].push_back({{"id", entry.frame_id}, {"error", entry.message}});
  report["summary"] = {{"frames_indexed", n},      {"frames_read", report["frames"].size()},
                       {"skipped", skips.count()}, {"by_split", by_split},
                       {"by_camera", by_camera},   {"by_scene_type", by_scene_type}};
  if (args.format == "json")
    std::cout << report.dump(2) << "\n";
  else
    print_text(report, std::cout);
}

}  // namespace

void add_info_command(CLI::App& app) {
  auto args = std::make_shared<InfoArgs>();
  CLI::App* cmd = app.add_subcommand("info", "Decode every selected frame and report its facts");
  cmd->add_option("--dataset", args->dataset.dataset, "Dataset reader")
      ->required()
      ->check(CLI::IsMember({"transcg", "cleargrasp"}));
  cmd->add_option("--root", args->dataset.root, "Dataset root folder")->required();
  cmd->add_option("--split", args->dataset.split, "TransCG split: train, test or all")
      ->capture_default_str()
      ->check(CLI::IsMember({"train", "test", "all"}));
  cmd->add_option("--camera", args->dataset.camera, "TransCG camera: d435, l515 or both")
      ->capture_default_str()
      ->check(CLI::IsMember({"d435", "l515", "both"}));
  cmd->add_option("--subset", args->dataset.subsets,
                  "ClearGrasp subset(s), e.g. real-val/d435, real-val, synthetic-val "
                  "(default: all present)");
  cmd->add_option("--on-error", args->on_error, "On an unreadable frame: fail, or skip and count")
      ->capture_default_str()
      ->check(CLI::IsMember({"fail", "skip"}));
  cmd->add_option("--format", args->format, "Output format")
      ->capture_default_str()
      ->check(CLI::IsMember({"text", "json"}));
  cmd->callback([args] { run_info(*args); });
}

}  // namespace hdc::cli
