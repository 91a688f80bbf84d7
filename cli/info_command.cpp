// `hdc-eval info`: per-frame facts of a dataset and a summary (jobs/info.h), as a text table or
// JSON; without --dataset, the registered dataset readers.
#include <algorithm>
#include <cstring>
#include <iomanip>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "cli/commands.h"
#include "cli/dataset_options.h"
#include "io/dataset_registry.h"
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

// The frame table: the id left-aligned, the numbers right-aligned. Each column is as wide as
// its widest cell plus one space (at least the usual width), so huge values (a focal length of
// 1e15 px, a long id) never run into the next column.
void print_frame_table(const json& frames, std::ostream& out) {
  struct Column {
    const char* header;
    const char* key;
    int precision;
    std::size_t width;  // the usual width, widened below where a cell needs it
  };
  std::vector<Column> columns = {{"id", "id", 0, 52},
                                 {"w", "width", 0, 6},
                                 {"h", "height", 0, 6},
                                 {"fx", "fx", 2, 9},
                                 {"fy", "fy", 2, 9},
                                 {"cx", "cx", 2, 9},
                                 {"cy", "cy", 2, 9},
                                 {"raw_ok", "raw_valid", 0, 9},
                                 {"gt_ok", "gt_valid", 0, 9},
                                 {"gt_nan", "gt_nan", 0, 8},
                                 {"mask", "mask_pixels", 0, 8},
                                 {"raw_min", "raw_min", 3, 8},
                                 {"raw_max", "raw_max", 3, 8},
                                 {"gt_min", "gt_min", 3, 8},
                                 {"gt_max", "gt_max", 3, 8}};
  std::vector<std::vector<std::string>> rows;
  for (const json& f : frames) {
    std::vector<std::string> cells;
    for (const Column& c : columns)
      cells.push_back(c.precision == 0 && f[c.key].is_string() ? f[c.key].get<std::string>()
                                                               : number(f[c.key], c.precision));
    rows.push_back(std::move(cells));
  }
  for (std::size_t i = 0; i < columns.size(); ++i) {
    columns[i].width = std::max(columns[i].width, std::strlen(columns[i].header) + 1);
    for (const auto& cells : rows)
      columns[i].width = std::max(columns[i].width, cells[i].size() + 1);
  }
  const auto print_row = [&](const std::vector<std::string>& cells) {
    out << std::left << std::setw(static_cast<int>(columns[0].width)) << cells[0] << std::right;
    for (std::size_t i = 1; i < columns.size(); ++i)
      out << std::setw(static_cast<int>(columns[i].width)) << cells[i];
    out << "\n";
  };
  std::vector<std::string> header;
  for (const Column& c : columns) header.push_back(c.header);
  print_row(header);
  for (const auto& cells : rows) print_row(cells);
}

void print_text(const json& report, std::ostream& out) {
  out << "dataset " << report["dataset"].get<std::string>() << " at "
      << report["root"].get<std::string>() << "\n";
  print_frame_table(report["frames"], out);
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

// The registered readers, one block each (--format json: jobs::dataset_readers_info).
void print_readers(std::ostream& out) {
  out << "dataset readers (--dataset NAME):\n";
  for (const io::DatasetReaderInfo& r : io::dataset_readers()) {
    out << "\n" << r.name << ": " << r.description << "\n";
    for (const io::ReaderOption& o : r.options)
      out << "  " << io::option_name(o.option, io::OptionSpelling::kCommandLine) << "  "
          << io::describe_option(o) << "\n";
    if (r.options.empty()) out << "  (no selection options)\n";
    out << "  default protocol: " << r.default_protocol << "\n";
    const io::FrameContents& f = r.frames;
    std::string parts;
    for (const auto& [name, carried] : {std::pair{"rgb", f.rgb},
                                        {"raw depth", f.raw_depth},
                                        {"GT depth", f.gt_depth},
                                        {"mask", f.mask},
                                        {"intrinsics", f.intrinsics},
                                        {"GT normals", r.gt_normals.path != nullptr},
                                        {"objects", f.objects}})
      if (carried) parts += (parts.empty() ? "" : ", ") + std::string(name);
    out << "  frames carry: " << parts << "\n";
    if (!f.note.empty()) out << "  note: " << f.note << "\n";
  }
}

void run_info(const InfoArgs& args) {
  check_dataset_arguments(args.dataset);
  if (args.dataset.dataset.empty()) {
    if (!args.dataset.root.empty()) throw std::runtime_error("--root needs --dataset");
    if (args.format == "json")
      std::cout << jobs::dataset_readers_info().dump(2) << "\n";
    else
      print_readers(std::cout);
    return;
  }
  if (args.dataset.root.empty()) throw std::runtime_error("--root is required with --dataset");
  const json report = jobs::dataset_info({args.dataset, io::parse_on_error(args.on_error), 0});
  if (args.format == "json")
    std::cout << report.dump(2) << "\n";
  else
    print_text(report, std::cout);
}

}  // namespace

void add_info_command(CLI::App& app) {
  auto args = std::make_shared<InfoArgs>();
  CLI::App* cmd = app.add_subcommand(
      "info",
      "Decode every selected frame and report its facts; without --dataset, list the dataset "
      "readers (their options, default protocol and what their frames carry)");
  add_dataset_options(*cmd, args->dataset, false);
  cmd->add_option("--on-error", args->on_error, "On an unreadable frame: fail, or skip and count")
      ->capture_default_str()
      ->check(CLI::IsMember({"fail", "skip"}));
  cmd->add_option("--format", args->format, "Output format")
      ->capture_default_str()
      ->check(CLI::IsMember({"text", "json"}));
  cmd->callback([args] { run_info(*args); });
}

}  // namespace hdc::cli
