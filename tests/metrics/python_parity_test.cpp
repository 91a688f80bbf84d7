// End to end: hdc-eval's main job against an independent numpy computation
// (tests/metrics/reference_eval.py reads the dataset files itself with cv2 / numpy).
#include <gtest/gtest.h>

#include "cli_fixture.h"

namespace hdc::test {
namespace {

int reference_check(const std::string& dataset, const std::filesystem::path& root,
                    const std::filesystem::path& out, std::string* output) {
  const auto script = source_dir() / "tests/metrics/reference_eval.py";
  return run_command("OPENCV_IO_ENABLE_OPENEXR=1 " + python3() + " " + quote(script) +
                         " --dataset " + dataset + " --root " + quote(root) + " --outdir " +
                         quote(out),
                     output);
}

using PythonParity = SynthTransCG;

TEST_F(PythonParity, SyntheticTransCGRawAndInpaintMatchNumpy) {
  const auto out = scratch("parity-transcg");
  std::string log;
  ASSERT_EQ(evaluate("--method raw --method inpaint --save-predictions --threads 2", out, &log), 0)
      << log;
  ASSERT_EQ(reference_check("transcg", root(), out, &log), 0) << log;
  EXPECT_NE(log.find("OK:"), std::string::npos) << log;
}

TEST_F(PythonParity, TransCGWithOtherDepthRangeAndCompatMatchesNumpy) {
  const auto out = scratch("parity-transcg-1m");
  std::string log;
  ASSERT_EQ(
      evaluate("--camera l515 --max-depth 1.0 --min-depth 0.2 --compat --method raw", out, &log), 0)
      << log;
  ASSERT_EQ(reference_check("transcg", root(), out, &log), 0) << log;
}

TEST_F(PythonParity, TwoStepResizeProtocolMatchesNumpy) {
  // reference_eval.py follows the protocol in summary.json, loader step included.
  const auto out = scratch("parity-two-step");
  std::string log;
  ASSERT_EQ(evaluate("--protocol tdcnet-code --method raw --method inpaint --save-predictions", out,
                     &log),
            0)
      << log;
  ASSERT_EQ(reference_check("transcg", root(), out, &log), 0) << log;
}

// The same predictions under `transcg` and `tdcnet-code` against numpy implementations written
// from the rules of each (tests/metrics/upstream_presets_reference.py), on frames built to hit
// the empty-mask, depth-range and exact-threshold rules.
TEST(UpstreamPresets, TransCGAndTDCNetCodeMatchTheirNumpyImplementations) {
  TempDir dir;
  std::string log;
  const auto script = source_dir() / "tests/metrics/upstream_presets_reference.py";
  const int rc = run_command(python3() + " " + quote(script) + " --hdc-eval " +
                                 quote(hdc_eval_exe()) + " --workdir " + quote(dir.path()),
                             &log);
  ASSERT_EQ(rc, 0) << log;
  EXPECT_NE(log.find("OK:"), std::string::npos) << log;
}

// `dreds-code` against a numpy implementation of SwinDRNet's inference metrics
// (tests/metrics/dreds_code_reference.py) on synthetic DREDS frames built to hit the 224-rows by
// 126-columns scoring size, an empty instance region, NaN/Inf GT and zero predictions.
TEST(UpstreamPresets, DredsCodeMatchesItsNumpyImplementation) {
  TempDir dir;
  std::string log;
  const auto script = source_dir() / "tests/metrics/dreds_code_reference.py";
  const int rc = run_command(python3() + " " + quote(script) + " --hdc-eval " +
                                 quote(hdc_eval_exe()) + " --workdir " + quote(dir.path()),
                             &log);
  ASSERT_EQ(rc, 0) << log;
  EXPECT_NE(log.find("OK:"), std::string::npos) << log;
}

// A model run inside the main job gets the input the upstream pipeline builds (float32 before the
// bilinear resize for tdcnet-code, float32 nearest for transcg-code): its predictions equal the
// PyTorch reference module's on that input to < 1e-6 m (tests/metrics/model_input_reference.py).
TEST(UpstreamPresets, ModelInputFollowsEachPresetsPipeline) {
  TempDir dir;
  std::string log;
  const auto script = source_dir() / "tests/metrics/model_input_reference.py";
  const auto weights = source_dir() / "data/demo-weights/tdcnet-demo-smfm0-btmfm0.h5";
  const int rc =
      run_command(python3() + " " + quote(script) + " --hdc-eval " + quote(hdc_eval_exe()) +
                      " --weights " + quote(weights) + " --workdir " + quote(dir.path()),
                  &log);
  ASSERT_EQ(rc, 0) << log;
  EXPECT_NE(log.find("OK:"), std::string::npos) << log;
}

TEST(PythonParityReal, ClearGraspRealFramesMatchNumpy) {
  const auto root = shared_fixture("cleargrasp-sample");
  if (!root) GTEST_SKIP() << "../shared/fixtures/cleargrasp-sample not present";
  TempDir dir;
  std::string log;
  const int rc = run_command(hdc_eval_exe() + " --dataset cleargrasp --root " + quote(*root) +
                                 " --protocol cleargrasp-real-val --method raw --method inpaint "
                                 "--save-predictions --out " +
                                 quote(dir / "out"),
                             &log);
  ASSERT_EQ(rc, 0) << log;
  ASSERT_EQ(reference_check("cleargrasp", *root, dir / "out", &log), 0) << log;
  EXPECT_NE(log.find("OK: 4 frames"), std::string::npos) << log;
}

}  // namespace
}  // namespace hdc::test
