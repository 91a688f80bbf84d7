// Truncated and random bytes fed to every decoder: the only acceptable outcomes are a value or
// an IoError (never a crash, a hang, another exception type or a sanitizer report).
#include <gtest/gtest.h>

#include <fstream>
#include <random>

#include "io/dataset.h"
#include "io/error.h"
#include "io/image.h"
#include "io/npy.h"
#include "io/synth.h"
#include "support/test_support.h"

namespace hdc::io {
namespace {

namespace fs = std::filesystem;
using hdc::test::TempDir;

std::string bytes_of(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void put(const fs::path& p, const std::string& bytes) {
  std::ofstream(p, std::ios::binary | std::ios::trunc) << bytes;
}

// Variants of `good`: every prefix length on a coarse grid, random byte flips, random garbage.
std::vector<std::string> mutations(const std::string& good, std::uint32_t seed) {
  std::vector<std::string> out;
  std::mt19937 rng(seed);
  const std::size_t step = std::max<std::size_t>(1, good.size() / 40);
  for (std::size_t n = 0; n < good.size(); n += step) out.push_back(good.substr(0, n));
  for (std::size_t n = 0; n < std::min<std::size_t>(good.size(), 64); ++n)
    out.push_back(good.substr(0, n));
  for (int i = 0; i < 40; ++i) {
    std::string flipped = good;
    const int flips = 1 + static_cast<int>(rng() % 8);
    for (int k = 0; k < flips; ++k) flipped[rng() % flipped.size()] = static_cast<char>(rng());
    out.push_back(flipped);
  }
  for (int i = 0; i < 10; ++i) {
    std::string garbage(rng() % 2048, '\0');
    for (char& c : garbage) c = static_cast<char>(rng());
    out.push_back(good.substr(0, std::min<std::size_t>(good.size(), 16)) + garbage);
  }
  return out;
}

template <typename F>
void survive(const std::vector<std::string>& inputs, const fs::path& path, F&& decode) {
  int errors = 0;
  for (const std::string& bytes : inputs) {
    put(path, bytes);
    try {
      decode();
    } catch (const IoError& e) {
      ++errors;
      EXPECT_NE(std::string(e.what()).find(path.string()), std::string::npos) << e.what();
    }
  }
  EXPECT_GT(errors, 0) << "no mutation of " << path << " was rejected";
}

TEST(Fuzz, ImageDecoders) {
  TempDir dir;
  cv::Mat depth(24, 32, CV_32FC1);
  cv::randu(depth, 0.2, 2.0);
  write_depth_png16(dir / "good.png", depth, 1000);
  write_depth_exr(dir / "good.exr", depth, true);
  cv::Mat rgb(24, 32, CV_8UC3);
  cv::randu(rgb, 0, 255);
  write_rgb(dir / "good.jpg", rgb);
  survive(mutations(bytes_of(dir / "good.png"), 1), dir / "f.png",
          [&] { read_depth(dir / "f.png", kMillimetres); });
  survive(mutations(bytes_of(dir / "good.png"), 2), dir / "m.png",
          [&] { read_mask(dir / "m.png"); });
  survive(mutations(bytes_of(dir / "good.exr"), 3), dir / "f.exr",
          [&] { read_depth(dir / "f.exr", DepthUnits(1.0)); });
  survive(mutations(bytes_of(dir / "good.jpg"), 4), dir / "f.jpg",
          [&] { read_rgb(dir / "f.jpg"); });
}

TEST(Fuzz, NpyDecoder) {
  TempDir dir;
  const double k[9] = {900, 0, 640, 0, 900, 360, 0, 0, 1};
  write_npy_f64(dir / "good.npy", {3, 3}, k);
  const std::string good = bytes_of(dir / "good.npy");
  survive(mutations(good, 5), dir / "f.npy", [&] { read_npy(dir / "f.npy"); });
  // Header-only edits: hostile shapes must not allocate absurd memory or overflow.
  for (const char* shape : {"(99999999999, 99999999999)", "(-3, 3)", "(3, 3, 0)", "()", "(3,)",
                            "(9223372036854775807,)"}) {
    std::string bytes = good;
    const auto at = bytes.find("(3, 3)");
    bytes.replace(at, 6, shape);
    put(dir / "s.npy", bytes);
    try {
      read_npy(dir / "s.npy");
    } catch (const IoError&) {
    }
  }
}

TEST(Fuzz, MetadataDecoders) {
  TempDir dir;
  synth::SynthOptions options;
  options.scenes = 2;
  options.perspectives = 1;
  options.width = 32;
  options.height = 24;
  synth::write_transcg(dir / "t", options);
  synth::write_cleargrasp(dir / "c", options);
  struct Target {
    fs::path file;
    DatasetOptions dataset;
    bool load;
  };
  const std::vector<Target> targets = {
      {dir / "t" / "metadata.json", {"transcg", dir / "t", "all", "both", {}}, false},
      {dir / "t" / "scene1" / "metadata.json", {"transcg", dir / "t", "all", "both", {}}, false},
      {dir / "c" / "real-val" / "d435" / "camera_intrinsics.yaml",
       {"cleargrasp", dir / "c", "test", "both", {"real-val"}},
       false},
      {dir / "c" / "synthetic-val" / "cup-with-waves-val" / "json-files" / "000000000-masks.json",
       {"cleargrasp", dir / "c", "test", "both", {"synthetic-val/cup-with-waves-val"}},
       true},
  };
  std::uint32_t seed = 10;
  for (const Target& t : targets) {
    const std::string good = bytes_of(t.file);
    survive(mutations(good, seed++), t.file, [&] {
      const auto dataset = open_dataset(t.dataset);
      if (t.load)
        for (std::size_t i = 0; i < dataset->size(); ++i) dataset->load(i);
    });
    put(t.file, good);
  }
}

}  // namespace
}  // namespace hdc::io
