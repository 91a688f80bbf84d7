// Parity with the upstream PyTorch code: the shared fixtures' state_dicts (upstream TDCNet and
// TransCG DFNet, random weights) are converted with tools/convert_checkpoint.py and run through
// `hdc-eval run-model`; the output must match the upstream pred.npy to 1e-4 m. Also the
// full-width HDCNet goldens, made at test time by tools/make_model_goldens.py --full-width.
#include <gtest/gtest.h>

#include <cmath>

#include "io/image.h"
#include "io/npy.h"
#include "io/png_libpng.h"
#include "model/model.h"
#include "model/weights_file.h"
#include "support/test_support.h"

namespace hdc::model {
namespace {

std::string quote(const std::filesystem::path& p) { return "'" + p.string() + "'"; }

double max_abs_diff(const std::vector<float>& a, const std::vector<float>& b) {
  EXPECT_EQ(a.size(), b.size());
  double m = 0.0;
  for (std::size_t i = 0; i < std::min(a.size(), b.size()); ++i) {
    if (!std::isfinite(a[i])) return INFINITY;
    m = std::max(m, static_cast<double>(std::fabs(a[i] - b[i])));
  }
  return m;
}

void convert(const std::string& arch, const std::filesystem::path& checkpoint,
             const std::filesystem::path& out) {
  std::string log;
  const int rc = hdc::test::run_command(
      hdc::test::python3() + " " +
          quote(hdc::test::source_dir() / "tools" / "convert_checkpoint.py") + " --arch " + arch +
          " --checkpoint " + quote(checkpoint) + " --out " + quote(out),
      &log);
  ASSERT_EQ(rc, 0) << log;
}

void upstream_parity(const std::string& arch, const std::string& fixture) {
  const auto dir = hdc::test::shared_fixture(fixture);
  if (!dir) GTEST_SKIP() << "shared fixture " << fixture << " is absent (../shared/fixtures)";
  hdc::test::TempDir tmp;
  const std::filesystem::path weights = tmp / (arch + ".h5"), pred = tmp / "pred.npy";
  convert(arch, *dir / "state_dict.pth", weights);
  std::string log;
  const int rc = hdc::test::run_command(hdc::test::hdc_eval_exe() + " run-model --weights " +
                                            quote(weights) + " --rgb " + quote(*dir / "rgb.npy") +
                                            " --depth " + quote(*dir / "depth.npy") + " --out " +
                                            quote(pred) + " --threads 2",
                                        &log);
  ASSERT_EQ(rc, 0) << log;
  const io::NpyArray ours = io::read_npy(pred), ref = io::read_npy(*dir / "pred.npy");
  EXPECT_EQ(ours.shape, ref.shape);
  const double diff = max_abs_diff(ours.data, ref.data);
  std::cout << fixture << ": max |diff| vs upstream = " << diff << " m (" << log << ")\n";
  EXPECT_LE(diff, 1e-4);
}

TEST(UpstreamParity, TdcNet) { upstream_parity("tdcnet", "tdcnet-golden"); }

TEST(UpstreamParity, DfNet) { upstream_parity("dfnet", "dfnet-golden"); }

// The optional bf16 path on the upstream TDCNet weights and their real ClearGrasp frame: its
// error against upstream's float32 output, in metres (reported; bounded loosely, as bf16 keeps
// 8 mantissa bits), and it must differ from fp32 at all (else it did not run in bf16).
TEST(UpstreamParity, TdcNetBf16ErrorIsSmallAndReported) {
  if (!hdc::model::bf16_supported()) GTEST_SKIP() << "this CPU has no native bf16 arithmetic";
  const auto dir = hdc::test::shared_fixture("tdcnet-golden");
  if (!dir) GTEST_SKIP() << "shared fixture tdcnet-golden is absent (../shared/fixtures)";
  hdc::test::TempDir tmp;
  convert("tdcnet", *dir / "state_dict.pth", tmp / "tdcnet.h5");
  Model m = Model::load(tmp / "tdcnet.h5");
  m.set_threads(2);
  const io::NpyArray rgb = io::read_npy(*dir / "rgb.npy"), depth = io::read_npy(*dir / "depth.npy");
  const io::NpyArray ref = io::read_npy(*dir / "pred.npy");
  const Tensor rgb_t(rgb.shape, rgb.data), depth_t(depth.shape, depth.data);
  const std::vector<float> fp32 = m.forward(rgb_t, depth_t).to_vector();
  m.set_precision(hdc::model::Precision::BF16);
  const std::vector<float> bf16 = m.forward(rgb_t, depth_t).to_vector();
  ASSERT_EQ(bf16.size(), ref.data.size());
  double mean = 0.0;
  for (std::size_t i = 0; i < bf16.size(); ++i) mean += std::fabs(bf16[i] - ref.data[i]);
  mean /= static_cast<double>(bf16.size());
  const double worst = max_abs_diff(bf16, ref.data);
  std::cout << "tdcnet-golden bf16: max |diff| vs upstream fp32 = " << worst
            << " m, mean |diff| = " << mean << " m\n";
  EXPECT_LE(worst, 0.02);
  EXPECT_LE(mean, 0.002);
  EXPECT_GT(max_abs_diff(bf16, fp32), 0.0);
}

TEST(Precision, NamesParseAndUnknownOnesAreRefused) {
  EXPECT_EQ(hdc::model::parse_precision("bf16"), hdc::model::Precision::BF16);
  EXPECT_EQ(hdc::model::parse_precision("fp32"), hdc::model::Precision::F32);
  EXPECT_STREQ(hdc::model::precision_name(hdc::model::Precision::BF16), "bf16");
  try {
    hdc::model::parse_precision("fp16");
    FAIL() << "fp16 accepted";
  } catch (const hdc::model::ModelError& e) {
    EXPECT_NE(std::string(e.what()).find("fp16"), std::string::npos) << e.what();
  }
}

TEST(FullWidthGoldens, MatchPyTorchReference) {
  hdc::test::TempDir tmp;
  std::string log;
  const int rc = hdc::test::run_command(
      hdc::test::python3() + " " +
          quote(hdc::test::source_dir() / "tools" / "make_model_goldens.py") +
          " --full-width --out " + quote(tmp.path()),
      &log);
  ASSERT_EQ(rc, 0) << log;
  int files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(tmp.path())) {
    if (entry.path().extension() != ".h5") continue;
    ++files;
    Model m = Model::load(entry.path());
    m.set_threads(2);
    const auto g = read_tensor_group(entry.path(), "/golden");
    const double diff =
        max_abs_diff(m.forward(g.at("rgb"), g.at("depth")).to_vector(), g.at("pred").to_vector());
    std::cout << entry.path().filename().string() << " (full width): max |diff| = " << diff
              << " m\n";
    EXPECT_LE(diff, 1e-4) << entry.path();
  }
  EXPECT_GE(files, 4) << "make_model_goldens.py --full-width wrote too few files:\n" << log;
}

// The command's image inputs: 8-bit PNG RGB (/255) and 16-bit PNG depth (* --depth-scale) give
// the same prediction as the equivalent arrays through the library.
TEST(RunModelCommand, ImageInputsAndPngOutput) {
  const std::filesystem::path weights =
      hdc::test::source_dir() / "tests" / "model" / "golden" / "hdcnet-smfm1-btmfm1-240x320.h5";
  hdc::test::TempDir tmp;
  const int h = 64, w = 80;
  cv::Mat bgr(h, w, CV_8UC3), mm(h, w, CV_16UC1);
  Tensor rgb = Tensor::map(3, h, w), depth({1, h, w});
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const unsigned char r = static_cast<unsigned char>(3 * x),
                          g = static_cast<unsigned char>(2 * y),
                          b = static_cast<unsigned char>((x * y) % 256);
      bgr.at<cv::Vec3b>(y, x) = {b, g, r};
      rgb.at(0, y, x) = r / 255.0f;
      rgb.at(1, y, x) = g / 255.0f;
      rgb.at(2, y, x) = b / 255.0f;
      const std::uint16_t d = (x > 20 && x < 40) ? 0 : static_cast<std::uint16_t>(500 + 7 * y + x);
      mm.at<std::uint16_t>(y, x) = d;
      depth[static_cast<std::int64_t>(y) * w + x] = static_cast<float>(d * 0.001);
    }
  hdc::io::write_png(tmp / "rgb.png", bgr, hdc::io::PngOrder::bgr);
  hdc::io::write_png(tmp / "depth.png", mm);
  std::string log;
  ASSERT_EQ(hdc::test::run_command(
                hdc::test::hdc_eval_exe() + " run-model --weights " + quote(weights) + " --rgb " +
                    quote(tmp / "rgb.png") + " --depth " + quote(tmp / "depth.png") +
                    " --depth-scale 0.001 --out " + quote(tmp / "pred.npy") + " --threads 1",
                &log),
            0)
      << log;
  Model m = Model::load(weights);
  m.set_threads(1);
  const Tensor expected = m.forward(rgb, depth);
  const io::NpyArray ours = io::read_npy(tmp / "pred.npy");
  EXPECT_EQ(ours.shape, (std::vector<std::int64_t>{1, h, w}));
  // Float rounding of the /255 and depth-scale conversions only; a wrong channel order or scale
  // would be off by centimetres or more.
  EXPECT_LE(max_abs_diff(ours.data, expected.to_vector()), 1e-5);
}

TEST(RunModelCommand, ErrorsAreOneLine) {
  hdc::test::TempDir tmp;
  std::string log;
  const int rc = hdc::test::run_command(
      hdc::test::hdc_eval_exe() + " run-model --weights " + quote(tmp / "missing.h5") +
          " --rgb x.npy --depth y.npy --out " + quote(tmp / "p.npy"),
      &log);
  EXPECT_EQ(rc != 0, true);
  EXPECT_NE(log.find("hdc-eval: error: weights file '"), std::string::npos) << log;
  EXPECT_NE(log.find("missing.h5': file does not exist"), std::string::npos) << log;
}

}  // namespace
}  // namespace hdc::model
