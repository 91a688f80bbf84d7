// `hdc-eval run-model`: one forward pass of a TDCNet/HDCNet/DFNet weights file on one RGB-D
// input, written as .npy, 16-bit PNG or EXR.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <opencv2/core.hpp>
#include <string>

#include "cli/commands.h"
#include "io/error.h"
#include "io/image.h"
#include "io/npy.h"
#include "jobs/model_tensor.h"
#include "model/model.h"

namespace hdc::cli {
namespace {

struct RunModelOptions {
  std::string weights, rgb, depth, out;
  int threads = 0;
  double depth_scale = 0.001;
};

bool is_npy(const std::string& path) { return std::filesystem::path(path).extension() == ".npy"; }

// (1, 3, H, W) in [0, 1].
model::Tensor load_rgb(const std::string& path) {
  if (is_npy(path)) {
    io::NpyArray a = io::read_npy(path);
    const auto& s = a.shape;
    if (!((s.size() == 4 && s[0] == 1 && s[1] == 3) || (s.size() == 3 && s[0] == 3)))
      throw io::IoError(path, "rgb array must have shape (1, 3, H, W) or (3, H, W)");
    model::Tensor t({1, 3, s[s.size() - 2], s[s.size() - 1]}, std::move(a.data));
    jobs::check_model_rgb(t, path);
    return t;
  }
  return jobs::rgb_tensor(io::read_rgb(path));
}

// (1, H, W) metres.
model::Tensor load_depth(const std::string& path, double scale) {
  if (is_npy(path)) {
    io::NpyArray a = io::read_npy(path);
    const auto& s = a.shape;
    if (!(s.size() == 2 || (s.size() == 3 && s[0] == 1)))
      throw io::IoError(path, "depth array must have shape (1, H, W) or (H, W)");
    return model::Tensor({1, s[s.size() - 2], s[s.size() - 1]}, std::move(a.data));
  }
  return jobs::depth_tensor(io::read_depth(path, io::DepthUnits(1.0 / scale)));
}

void write_prediction(const std::string& path, const model::Tensor& pred, double scale) {
  const std::filesystem::path p(path);
  if (p.extension() == ".npy") {
    io::write_npy(p, pred.shape(), pred.data());
    return;
  }
  const int h = static_cast<int>(pred.dim(1)), w = static_cast<int>(pred.dim(2));
  cv::Mat metres(h, w, CV_32FC1, const_cast<float*>(pred.data()));
  if (p.extension() == ".png")
    io::write_depth_png16(p, metres, 1.0 / scale);
  else if (p.extension() == ".exr")
    io::write_depth_exr(p, metres);
  else
    throw io::IoError(path,
                      "output must end in .npy, .png (16-bit, units of --depth-scale) or .exr");
}

}  // namespace

void add_run_model_command(CLI::App& app) {
  auto opts = std::make_shared<RunModelOptions>();
  CLI::App* cmd = app.add_subcommand(
      "run-model", "Run a TDCNet/HDCNet/DFNet weights file (HDF5) on one RGB-D input on the CPU");
  cmd->add_option("--weights", opts->weights, "weights file (.h5, format v1)")->required();
  cmd->add_option("--rgb", opts->rgb, "RGB: .npy (1,3,H,W)/(3,H,W) in [0,1], or PNG/JPEG")
      ->required();
  cmd->add_option(
         "--depth", opts->depth,
         "raw depth: .npy (1,H,W)/(H,W) metres, 16-bit PNG (x --depth-scale) or EXR metres")
      ->required();
  cmd->add_option("--out", opts->out, "prediction: .npy (1,H,W) metres, .png (16-bit) or .exr")
      ->required();
  cmd->add_option("--threads", opts->threads, "worker threads (0 = all cores)");
  cmd->add_option("--depth-scale", opts->depth_scale,
                  "metres per unit of a 16-bit PNG depth (input and output)")
      ->check(CLI::PositiveNumber);
  cmd->callback([opts] {
    namespace fs = std::filesystem;
    for (const std::string* input : {&opts->weights, &opts->rgb, &opts->depth}) {
      std::error_code ec;
      if (fs::weakly_canonical(opts->out, ec) == fs::weakly_canonical(*input, ec) ||
          fs::equivalent(opts->out, *input, ec))
        throw io::IoError(opts->out, "--out is an input of this command (" + *input +
                                         "); it would be overwritten");
    }
    model::Model m = model::Model::load(opts->weights);
    m.set_threads(opts->threads);
    const model::Tensor rgb = load_rgb(opts->rgb);
    const model::Tensor depth = load_depth(opts->depth, opts->depth_scale);
    jobs::check_model_depth(depth, opts->depth);
    const auto start = std::chrono::steady_clock::now();
    const model::Tensor pred = m.forward(rgb, depth);
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    write_prediction(opts->out, pred, opts->depth_scale);
    std::cout << "wrote " << opts->out << " (arch " << m.arch() << ", " << pred.dim(1) << "x"
              << pred.dim(2) << ", forward " << seconds << " s)\n";
  });
}

}  // namespace hdc::cli
