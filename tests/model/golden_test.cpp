// Parity on the committed reduced-width goldens (tests/model/golden, written by
// tools/make_model_goldens.py from the PyTorch reference modules): every HDCNet SMFM/BTMFM
// variant and DFNet, at 240x320 and at the odd size 250x333, max |diff| <= 1e-4 m.
#include <gtest/gtest.h>

#include <cmath>

#include "model/model.h"
#include "model/weights_file.h"
#include "model_test_support.h"
#include "support/test_support.h"

namespace hdc::model {
namespace {

using model_tests::max_abs_diff;

class ReducedGolden : public testing::TestWithParam<std::string> {};

TEST_P(ReducedGolden, MatchesPyTorchReference) {
  const std::filesystem::path path =
      hdc::test::source_dir() / "tests" / "model" / "golden" / GetParam();
  ASSERT_TRUE(std::filesystem::exists(path))
      << path << " is missing (tools/make_model_goldens.py writes it)";
  Model m = Model::load(path);
  m.set_threads(2);
  const auto g = read_tensor_group(path, "/golden");
  const Tensor pred = m.forward(g.at("rgb"), g.at("depth"));
  const double diff = max_abs_diff(pred, g.at("pred"));
  RecordProperty("max_abs_diff", std::to_string(diff));
  std::cout << GetParam() << ": max |diff| = " << diff << " m\n";
  EXPECT_LE(diff, 1e-4);
}

INSTANTIATE_TEST_SUITE_P(
    AllVariants, ReducedGolden,
    testing::Values("hdcnet-smfm0-btmfm0-240x320.h5", "hdcnet-smfm0-btmfm0-250x333.h5",
                    "hdcnet-smfm1-btmfm0-240x320.h5", "hdcnet-smfm1-btmfm0-250x333.h5",
                    "hdcnet-smfm0-btmfm1-240x320.h5", "hdcnet-smfm0-btmfm1-250x333.h5",
                    "hdcnet-smfm1-btmfm1-240x320.h5", "hdcnet-smfm1-btmfm1-250x333.h5",
                    "dfnet-240x320.h5", "dfnet-250x333.h5"),
    [](const testing::TestParamInfo<std::string>& info) {
      std::string name = info.param.substr(0, info.param.size() - 3);
      for (char& c : name)
        if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
      return name;
    });

}  // namespace
}  // namespace hdc::model
