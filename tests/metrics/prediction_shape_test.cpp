// A prediction no documented resize explains is refused, not stretched and
// scored. Point 14: a frame list (--exclude) with bytes that are not UTF-8 is a clear error.
#include <gtest/gtest.h>

#include <fstream>

#include "io/error.h"
#include "metrics/error.h"
#include "metrics/protocol.h"
#include "metrics/scoring_reference.h"
#include "runs/evaluation.h"
#include "support/test_support.h"

namespace hdc::runs {
namespace {

std::string shape_error(cv::Size prediction, cv::Size frame, const Protocol& p) {
  try {
    check_prediction_shape(prediction, frame, p, "scene1/0/d435", "preds.h5");
  } catch (const MetricsError& e) {
    return e.what();
  }
  return {};
}

TEST(PredictionShape, DocumentedSizesPassOthersAreRefused) {
  const cv::Size frame(1280, 720);
  for (const char* name : {"transcg", "cleargrasp", "tdcnet-code"}) {
    const Protocol p = make_protocol(name);
    // The frame's size, the loader's and the scoring size, and scalings of them, pass.
    for (const cv::Size ok : {frame, cv::Size(640, 360), cv::Size(641, 360), cv::Size(320, 240),
                              cv::Size(256, 144), cv::Size(p.score_width, p.score_height)})
      EXPECT_EQ(shape_error(ok, frame, p), "") << name << " " << ok;
    for (const cv::Size bad : {cv::Size(7, 1000), cv::Size(3, 3), cv::Size(720, 1280)}) {
      const std::string m = shape_error(bad, frame, p);
      EXPECT_NE(
          m.find("prediction is " + std::to_string(bad.width) + "x" + std::to_string(bad.height)),
          std::string::npos)
          << name << ": " << m;
      EXPECT_NE(m.find("preds.h5"), std::string::npos) << m;
      EXPECT_NE(m.find("scene1/0/d435"), std::string::npos) << m;
    }
  }
}

TEST(FrameList, NonUtf8LineIsAClearError) {
  hdc::test::TempDir dir;
  std::ofstream(dir / "exclude.txt") << "scene1/0/d435\nscene\xff/1/d435\n";
  try {
    read_frame_list(dir / "exclude.txt");
    ADD_FAILURE() << "no error";
  } catch (const io::IoError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find((dir / "exclude.txt").string()), std::string::npos) << m;
    EXPECT_NE(m.find("line 2 is not valid UTF-8: scene\\xFF/1/d435"), std::string::npos) << m;
  }
}

}  // namespace
}  // namespace hdc::runs
