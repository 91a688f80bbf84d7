// `hdc-eval info`: per-frame facts of a dataset and a summary (jobs/info.h), as a text table or
// JSON.
#include <iomanip>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>

#include "cli/commands.h"
#include "jobs/info.h"

namespace hdc::cli {
namespace {

using nlohmann::json;

struct InfoArgs {
  io::DatasetOptions dataset;
  std::string on_error = "fail";
  std::string format = "text";
};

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
  const json report = jobs::dataset_info({args.dataset, io::parse_on_error(args.on_error), 0});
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
