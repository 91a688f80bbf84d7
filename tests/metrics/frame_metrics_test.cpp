// Hand-computed cases for every metric and every mask rule. Values are chosen to be exactly
// representable in float so most expectations are exact.
#include "metrics/frame_metrics.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "metrics/error.h"
#include "metrics/protocol.h"
#include "metrics/scoring_reference.h"

namespace hdc::metrics {
namespace {

// A protocol scoring at the frame's own (tiny) size, so no resizing is involved.
Protocol tiny(const std::string& name, int w, int h) {
  Protocol p = make_protocol(name);
  p.score_width = w;
  p.score_height = h;
  return p;
}

io::Frame frame_of(const cv::Mat& gt, const cv::Mat& mask) {
  io::Frame f;
  f.id = "test/frame";
  f.gt_depth = gt;
  f.mask = mask;
  f.raw_depth = gt.clone();
  return f;
}

FrameScore score(const cv::Mat& pred, const cv::Mat& gt, const cv::Mat& mask, const Protocol& p) {
  const ScoringReference ref = prepare_reference(frame_of(gt, mask), p);
  return score_frame(prediction_at_scoring_size(pred, p, "test/frame"), ref, p);
}

const float kNaN = std::numeric_limits<float>::quiet_NaN();
const float kInf = std::numeric_limits<float>::infinity();

TEST(FrameMetrics, EveryMetricOnFourPixels) {
  // GT 1.0, 0.5, 1.25, 0.75; prediction 1.03125, 0.53125, 1.5, 0.75; all in the mask.
  //  |e|     = 0.03125, 0.03125, 0.25, 0           -> MAE  = 0.3125 / 4 = 0.078125
  //  e^2     = 0.0009765625 x2, 0.0625, 0          -> RMSE = sqrt(0.064453125 / 4)
  //  |e|/g   = 0.03125, 0.0625, 0.2, 0             -> REL  = 0.29375 / 4 = 0.0734375
  //  ratio   = 1.03125, 1.0625, 1.2, 1.0
  //  d105: {1.03125, 1.0} = 50%; d110: + 1.0625 = 75%; d125: + 1.2 = 100%.
  const cv::Mat gt = (cv::Mat_<float>(2, 2) << 1.0f, 0.5f, 1.25f, 0.75f);
  const cv::Mat pred = (cv::Mat_<float>(2, 2) << 1.03125f, 0.53125f, 1.5f, 0.75f);
  const cv::Mat mask(2, 2, CV_8UC1, cv::Scalar(255));
  const FrameScore s = score(pred, gt, mask, tiny("transcg", 2, 2));
  ASSERT_EQ(s.object.pixels, 4u);
  const auto v = metric_values(s.object);
  ASSERT_TRUE(v);
  EXPECT_DOUBLE_EQ(v->rmse, std::sqrt(0.064453125 / 4));
  EXPECT_DOUBLE_EQ(v->mae, 0.078125);
  EXPECT_NEAR(v->rel, 0.0734375, 1e-15);
  EXPECT_DOUBLE_EQ(v->d105, 50.0);
  EXPECT_DOUBLE_EQ(v->d110, 75.0);
  EXPECT_DOUBLE_EQ(v->d125, 100.0);
  EXPECT_EQ(s.object.invalid_predictions, 0u);
  // Everything is in the object mask, so the whole-image set is the same.
  EXPECT_EQ(s.whole.pixels, 4u);
  EXPECT_DOUBLE_EQ(s.whole.sum_absolute_error, s.object.sum_absolute_error);
}

TEST(FrameMetrics, TransCGMaskRules) {
  // GT    [1.0, 0.2, NaN ]   mask [255, 255, 255]   prediction [1.0, 1.0, 1.0 ]
  //       [1.6, 0.5, 1.0 ]        [255,   0, 255]              [1.0, 1.0, 1.25]
  // 0.2 < 0.3 and 1.6 > 1.5 leave the depth range -> GT 0 -> not valid; NaN -> 0.
  // Object set: (0,0) e=0 and (1,2) e=0.25, ratio exactly 1.25 (NOT < 1.25).
  //   MAE 0.125, RMSE sqrt(0.0625/2), REL 0.125, every delta 50%.
  // Whole image adds (1,1): GT 0.5, d 1.0: e 0.5, rel 1.0, ratio 2.
  //   MAE 0.75/3 = 0.25, RMSE sqrt(0.3125/3), REL 1.25/3, every delta 100/3 %.
  const cv::Mat gt = (cv::Mat_<float>(2, 3) << 1.0f, 0.2f, kNaN, 1.6f, 0.5f, 1.0f);
  const cv::Mat mask = (cv::Mat_<std::uint8_t>(2, 3) << 255, 255, 255, 255, 0, 255);
  const cv::Mat pred = (cv::Mat_<float>(2, 3) << 1.0f, 1.0f, 1.0f, 1.0f, 1.0f, 1.25f);
  const Protocol p = tiny("transcg", 3, 2);
  const FrameScore s = score(pred, gt, mask, p);
  ASSERT_EQ(s.object.pixels, 2u);
  const auto o = metric_values(s.object);
  EXPECT_DOUBLE_EQ(o->mae, 0.125);
  EXPECT_DOUBLE_EQ(o->rmse, std::sqrt(0.0625 / 2));
  EXPECT_DOUBLE_EQ(o->rel, 0.125);
  EXPECT_DOUBLE_EQ(o->d105, 50.0);
  EXPECT_DOUBLE_EQ(o->d110, 50.0);
  EXPECT_DOUBLE_EQ(o->d125, 50.0);
  ASSERT_EQ(s.whole.pixels, 3u);
  const auto w = metric_values(s.whole);
  EXPECT_DOUBLE_EQ(w->mae, 0.25);
  EXPECT_DOUBLE_EQ(w->rmse, std::sqrt(0.3125 / 3));
  EXPECT_DOUBLE_EQ(w->rel, 1.25 / 3);
  EXPECT_DOUBLE_EQ(w->d105, 100.0 / 3);
  EXPECT_DOUBLE_EQ(w->d125, 100.0 / 3);

  // The depth range is a parameter: with 0.1..2.0 the 0.2 and 1.6 pixels become valid.
  Protocol wide = p;
  wide.gt_min_depth = 0.1;
  wide.gt_max_depth = 2.0;
  const FrameScore s2 = score(pred, gt, mask, wide);
  EXPECT_EQ(s2.object.pixels, 4u);  // (0,0), (0,1), (1,0), (1,2)
  EXPECT_EQ(s2.whole.pixels, 5u);   // + (1,1); NaN stays out
}

TEST(FrameMetrics, TransCGZeroMaskThreshold) {
  // Without a depth range (bounds 0), only the zero mask GT >= 0.01 m decides:
  // GT 0.009 is out, 0.01 (the same float as the threshold) is in, 0 is out.
  Protocol p = tiny("transcg", 3, 1);
  p.gt_min_depth = 0.0;
  p.gt_max_depth = 0.0;
  const cv::Mat gt = (cv::Mat_<float>(1, 3) << 0.009f, 0.01f, 0.0f);
  const cv::Mat mask(1, 3, CV_8UC1, cv::Scalar(255));
  const cv::Mat pred(1, 3, CV_32FC1, cv::Scalar(0.01f));
  const FrameScore s = score(pred, gt, mask, p);
  EXPECT_EQ(s.object.pixels, 1u);
  EXPECT_EQ(s.object.sum_absolute_error, 0.0);
}

TEST(FrameMetrics, ClearGraspMaskRules) {
  // M = GT > 0 AND mask; NaN / Inf GT -> 0; no depth range on GT, no 0.01 floor.
  // GT [0.005, 2.0, NaN, Inf, 0.0, 1.0], mask 255 except the last pixel.
  // Object set: 0.005 (d 0.005, e 0) and 2.0 (d 2.5: e 0.5, rel 0.25, ratio 1.25 -> outside).
  const cv::Mat gt = (cv::Mat_<float>(1, 6) << 0.005f, 2.0f, kNaN, kInf, 0.0f, 1.0f);
  const cv::Mat mask = (cv::Mat_<std::uint8_t>(1, 6) << 255, 255, 255, 255, 255, 0);
  const cv::Mat pred = (cv::Mat_<float>(1, 6) << 0.005f, 2.5f, 1.0f, 1.0f, 1.0f, 1.0f);
  const FrameScore s = score(pred, gt, mask, tiny("cleargrasp", 6, 1));
  ASSERT_EQ(s.object.pixels, 2u);
  const auto o = metric_values(s.object);
  EXPECT_DOUBLE_EQ(o->mae, 0.25);
  EXPECT_DOUBLE_EQ(o->rel, 0.125);
  EXPECT_DOUBLE_EQ(o->d105, 50.0);
  EXPECT_DOUBLE_EQ(o->d125, 50.0);
  EXPECT_EQ(s.whole.pixels, 3u);  // + the unmasked GT 1.0 pixel (e 0)
}

TEST(FrameMetrics, RelNearZeroGroundTruthStaysFinite) {
  // ClearGrasp keeps any GT > 0: GT 1e-3 with prediction 2e-3 has REL ~1 (not a blow-up), and
  // GT 1e-6 with prediction 1e-3 has REL ~999: large but finite and exactly |d-g|/g.
  const cv::Mat gt = (cv::Mat_<float>(1, 2) << 1e-3f, 1e-6f);
  const cv::Mat pred = (cv::Mat_<float>(1, 2) << 2e-3f, 1e-3f);
  const cv::Mat mask(1, 2, CV_8UC1, cv::Scalar(255));
  const FrameScore s = score(pred, gt, mask, tiny("cleargrasp", 2, 1));
  const double g0 = 1e-3f, d0 = 2e-3f, g1 = 1e-6f, d1 = 1e-3f;
  const double expected = ((d0 - g0) / g0 + (d1 - g1) / g1) / 2;
  const auto v = metric_values(s.object);
  EXPECT_DOUBLE_EQ(v->rel, expected);
  EXPECT_TRUE(std::isfinite(v->rel));
  EXPECT_NEAR(v->rel, (1.0 + 999.0) / 2, 1e-3);
}

TEST(FrameMetrics, ZeroAndNonFinitePredictionsAreFailures) {
  // GT 1.0 everywhere. Predictions 0, NaN, +Inf, -Inf, -1 all score as d = 0: e = 1, rel = 1,
  // outside every threshold; the sixth pixel is exact.
  //  MAE = 5/6, RMSE = sqrt(5/6), REL = 5/6, each delta = 100/6 %, 5 invalid predictions.
  const cv::Mat gt(1, 6, CV_32FC1, cv::Scalar(1.0f));
  const cv::Mat pred = (cv::Mat_<float>(1, 6) << 0.0f, kNaN, kInf, -kInf, -1.0f, 1.0f);
  const cv::Mat mask(1, 6, CV_8UC1, cv::Scalar(255));
  const FrameScore s = score(pred, gt, mask, tiny("transcg", 6, 1));
  const auto v = metric_values(s.object);
  ASSERT_TRUE(v);
  EXPECT_DOUBLE_EQ(v->mae, 5.0 / 6);
  EXPECT_DOUBLE_EQ(v->rmse, std::sqrt(5.0 / 6));
  EXPECT_DOUBLE_EQ(v->rel, 5.0 / 6);
  EXPECT_DOUBLE_EQ(v->d105, 100.0 / 6);
  EXPECT_DOUBLE_EQ(v->d110, 100.0 / 6);
  EXPECT_DOUBLE_EQ(v->d125, 100.0 / 6);
  EXPECT_EQ(s.object.invalid_predictions, 5u);
}

TEST(FrameMetrics, EmptySetHasNoValues) {
  const cv::Mat gt(2, 2, CV_32FC1, cv::Scalar(1.0f));
  const cv::Mat mask(2, 2, CV_8UC1, cv::Scalar(0));
  const FrameScore s = score(gt, gt, mask, tiny("transcg", 2, 2));
  EXPECT_EQ(s.object.pixels, 0u);
  EXPECT_FALSE(metric_values(s.object).has_value());
  EXPECT_EQ(s.whole.pixels, 4u);
}

TEST(FrameMetrics, DepthBinsSplitTheObjectSet) {
  // transcg bins [0.3,0.5) [0.5,0.7) ... [1.3,1.5]: GT 0.3 -> bin 0, 0.5 -> bin 1, 1.5 -> last.
  const cv::Mat gt = (cv::Mat_<float>(1, 3) << 0.3f, 0.5f, 1.5f);
  const cv::Mat mask(1, 3, CV_8UC1, cv::Scalar(255));
  const FrameScore s = score(gt, gt, mask, tiny("transcg", 3, 1));
  ASSERT_EQ(s.bins.size(), 6u);
  EXPECT_EQ(s.bins[0].pixels, 1u);
  EXPECT_EQ(s.bins[1].pixels, 1u);
  EXPECT_EQ(s.bins[5].pixels, 1u);
  EXPECT_EQ(s.bins[2].pixels + s.bins[3].pixels + s.bins[4].pixels, 0u);
}

TEST(FrameMetrics, InputPreparationPerProtocol) {
  const cv::Mat raw = (cv::Mat_<float>(1, 5) << 0.05f, 0.2f, 1.0f, 1.7f, kNaN);
  const cv::Mat t = prepare_input_depth(raw, make_protocol("transcg"));
  // TransCG: outside 0.3..1.5 -> 0.
  EXPECT_EQ(t.at<float>(0), 0.0f);
  EXPECT_EQ(t.at<float>(1), 0.0f);
  EXPECT_EQ(t.at<float>(2), 1.0f);
  EXPECT_EQ(t.at<float>(3), 0.0f);
  EXPECT_EQ(t.at<float>(4), 0.0f);
  const cv::Mat c = prepare_input_depth(raw, make_protocol("cleargrasp"));
  // ClearGrasp: < 0.1 -> 0, > 1.5 clamped to 1.5.
  EXPECT_EQ(c.at<float>(0), 0.0f);
  EXPECT_EQ(c.at<float>(1), 0.2f);
  EXPECT_EQ(c.at<float>(3), 1.5f);
  EXPECT_EQ(c.at<float>(4), 0.0f);
}

TEST(FrameMetrics, WrongPredictionTypeIsAnError) {
  const cv::Mat gt(2, 2, CV_32FC1, cv::Scalar(1.0f));
  const cv::Mat mask(2, 2, CV_8UC1, cv::Scalar(255));
  const cv::Mat pred(2, 2, CV_16UC1, cv::Scalar(1000));
  EXPECT_THROW(score(pred, gt, mask, tiny("transcg", 2, 2)), MetricsError);
}

// The units sanity check: a prediction in the wrong unit is named, never converted.
TEST(FrameMetrics, UnitsCheckNamesPredictionsInTheWrongUnitAndChangesNoNumber) {
  cv::Mat gt(8, 8, CV_32FC1);
  cv::randu(gt, 0.4, 1.2);
  const cv::Mat mask(8, 8, CV_8UC1, cv::Scalar(255));
  const Protocol p = tiny("cleargrasp", 8, 8);
  EXPECT_EQ(score(gt * 1.03, gt, mask, p).units, "");
  const FrameScore mm = score(gt * 1000.0, gt, mask, p);
  EXPECT_EQ(mm.units, "x0.001");
  EXPECT_EQ(units_finding_text(mm.units), "predictions in millimetres, GT in metres");
  EXPECT_EQ(score(gt * 0.001, gt, mask, p).units, "x1000");
  EXPECT_EQ(score(gt * 4.0, gt, mask, p).units, "x0.25");
  EXPECT_EQ(score(gt * 0.25 * 1.1, gt, mask, p).units, "x4");  // noisy, still near
  EXPECT_EQ(score(gt * 2.0, gt, mask, p).units, "");             // wrong, but no unit mix-up
  EXPECT_EQ(score(cv::Mat::zeros(8, 8, CV_32FC1), gt, mask, p).units, "all-invalid");
  // The numbers are those of the prediction as given.
  const auto v = metric_values(mm.object);
  ASSERT_TRUE(v);
  EXPECT_GT(v->rmse, 100.0);
}

}  // namespace
}  // namespace hdc::metrics
