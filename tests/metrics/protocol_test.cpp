// Protocol parameters, the nearest-resize rule, and scale invariance of `transcg` scoring.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <opencv2/imgproc.hpp>
#include <random>
#include <string>

#include "metrics/error.h"
#include "metrics/frame_metrics.h"
#include "metrics/nearest_resize.h"
#include "metrics/protocol.h"
#include "metrics/protocol_rules.h"
#include "metrics/scoring_reference.h"

namespace hdc::metrics {
namespace {

TEST(Protocol, NamedProtocolsHaveThePublishedParameters) {
  const Protocol t = make_protocol("transcg");
  EXPECT_EQ(t.score_width, 320);
  EXPECT_EQ(t.score_height, 240);
  EXPECT_DOUBLE_EQ(t.gt_min_depth, 0.3);
  EXPECT_DOUBLE_EQ(t.gt_max_depth, 1.5);
  EXPECT_DOUBLE_EQ(t.valid_gt_min, 0.01);
  EXPECT_TRUE(t.valid_gt_min_inclusive);
  const Protocol c = make_protocol("cleargrasp");
  EXPECT_EQ(c.score_width, 256);
  EXPECT_EQ(c.score_height, 144);
  EXPECT_FALSE(c.valid_gt_min_inclusive);
  EXPECT_EQ(c.input_above_max, "clamp");
  EXPECT_EQ(make_protocol("cleargrasp-real-val").frame_set,
            std::vector<std::string>{"real-val/d435"});
  EXPECT_THROW(make_protocol("nyu"), MetricsError);
  for (const auto& name : protocol_names()) EXPECT_EQ(make_protocol(name).invalid_reason(), "");
}

TEST(Protocol, JsonRoundTripKeepsEveryParameter) {
  Protocol p = make_protocol("transcg");
  p.gt_max_depth = 1.0;
  p.input_max_depth = 1.0;
  p.empty_mask = EmptyMaskRule::kZeroErrorFullDelta;
  p.failed_frame = FailedFrameRule::kCountAsZero;
  p.rgb_input = RgbInput::kF32Bilinear;
  p.loader_width = 640;
  p.loader_height = 480;
  const nlohmann::json j = to_json(p);
  EXPECT_EQ(j.at("gt_max_depth").get<double>(), 1.0);
  EXPECT_EQ(j.at("empty_mask_rule").get<std::string>(), "zero-error-full-delta");
  EXPECT_EQ(j.at("rgb_input").get<std::string>(), "f32-bilinear");
  EXPECT_EQ(j.at("failed_frame_rule").get<std::string>(), "count-as-zero");
  const Protocol q = protocol_from_json(j);
  EXPECT_EQ(to_json(q), j);
  for (const auto& name : protocol_names()) {
    EXPECT_EQ(to_json(protocol_from_json(to_json(make_protocol(name)))),
              to_json(make_protocol(name)));
  }
}

TEST(Protocol, OlderJsonWithTheCompatFlagStillReads) {
  nlohmann::json j = to_json(make_protocol("transcg"));
  j.erase("empty_mask_rule");
  j.erase("rgb_input");
  j.erase("failed_frame_rule");
  j.erase("loader_width");
  j.erase("loader_height");
  j["compat_empty_mask"] = true;
  const Protocol p = protocol_from_json(j);
  EXPECT_EQ(p.empty_mask, EmptyMaskRule::kZeroErrorFullDelta);
  EXPECT_EQ(p.rgb_input, RgbInput::kU8Bilinear);
  EXPECT_EQ(p.loader_width, 0);
  j["empty_mask_rule"] = "sometimes";
  EXPECT_THROW(protocol_from_json(j), MetricsError);
}

TEST(Protocol, UpstreamPresetsHaveTheirRepositoriesRules) {
  const Protocol t = make_protocol("tdcnet-code");
  EXPECT_EQ(t.loader_width, 320);
  EXPECT_EQ(t.loader_height, 240);
  EXPECT_EQ(t.score_width, 256);
  EXPECT_EQ(t.score_height, 144);
  EXPECT_DOUBLE_EQ(t.gt_max_depth, 10.0);
  EXPECT_DOUBLE_EQ(t.input_max_depth, 10.0);
  EXPECT_EQ(t.empty_mask, EmptyMaskRule::kZeroErrorZeroDelta);
  EXPECT_EQ(t.rgb_input, RgbInput::kF32Bilinear);
  const Protocol g = make_protocol("transcg-code");
  EXPECT_EQ(g.loader_width, 0);
  EXPECT_EQ(g.score_width, 320);
  EXPECT_DOUBLE_EQ(g.valid_gt_min, 0.1);
  EXPECT_EQ(g.empty_mask, EmptyMaskRule::kNan);
  EXPECT_EQ(g.rgb_input, RgbInput::kF32Nearest);
  EXPECT_EQ(make_protocol("cleargrasp").loader_width, 0);  // one step: ClearGrasp's own script
  EXPECT_EQ(make_protocol("cleargrasp-two-step").loader_width, 320);
  EXPECT_EQ(make_protocol("cleargrasp-code").empty_mask, EmptyMaskRule::kNan);
  EXPECT_EQ(make_protocol("cleargrasp-code").failed_frame, FailedFrameRule::kCountAsZero);
  EXPECT_EQ(make_protocol("cleargrasp").failed_frame, FailedFrameRule::kExclude);
  // SwinDRNet: 224x224 loader, then torch's size=[224, 126] = 224 rows by 126 columns.
  const Protocol d = make_protocol("dreds-code");
  EXPECT_EQ(d.loader_width, 224);
  EXPECT_EQ(d.loader_height, 224);
  EXPECT_EQ(d.score_width, 126);
  EXPECT_EQ(d.score_height, 224);
  EXPECT_DOUBLE_EQ(d.valid_gt_min, 0.0);
  EXPECT_FALSE(d.valid_gt_min_inclusive);
  EXPECT_DOUBLE_EQ(d.gt_min_depth, 0.0);
  EXPECT_DOUBLE_EQ(d.gt_max_depth, 0.0);
  EXPECT_EQ(d.empty_mask, EmptyMaskRule::kExclude);
  EXPECT_EQ(d.failed_frame, FailedFrameRule::kExclude);
  EXPECT_EQ(d.model_input_width, 224);
  EXPECT_EQ(d.model_input_height, 224);
  EXPECT_EQ(d.rgb_input, RgbInput::kF32Nearest);
  EXPECT_EQ(d.thresholds, (std::vector<double>{1.05, 1.10, 1.25}));
  EXPECT_EQ(default_protocol_for("dreds"), "dreds-code");
  EXPECT_EQ(default_protocol_for("std"), "dreds-code");
  // The paper protocols stay the defaults.
  EXPECT_EQ(default_protocol_for("transcg"), "transcg");
  EXPECT_EQ(make_protocol("transcg").empty_mask, EmptyMaskRule::kExclude);
}

TEST(ProtocolRules, EveryPresetRuleNamesItsSourceAndDiffsAreRuleByRule) {
  for (const auto& name : protocol_names()) {
    const auto rules = protocol_rules(make_protocol(name));
    ASSERT_EQ(rules.size(), protocol_rule_keys().size()) << name;
    for (const auto& r : rules) EXPECT_FALSE(r.source.empty()) << name << " " << r.key;
  }
  const auto a = protocol_rules(make_protocol("transcg"));
  const auto b = protocol_rules(make_protocol("tdcnet-code"));
  std::vector<std::string> differ;
  for (std::size_t k = 0; k < a.size(); ++k)
    if (a[k].value != b[k].value) differ.push_back(a[k].key);
  EXPECT_EQ(differ, (std::vector<std::string>{"resize", "gt_range", "empty_mask", "input_depth",
                                              "rgb_input"}));
  // Taking every differing rule from the other preset gives its scoring parameters.
  Protocol p = make_protocol("transcg");
  for (const auto& key : differ) take_rule(p, make_protocol("tdcnet-code"), key);
  p.name = "tdcnet-code";
  p.description = make_protocol("tdcnet-code").description;
  p.depth_bin_edges = make_protocol("tdcnet-code").depth_bin_edges;
  EXPECT_EQ(to_json(p), to_json(make_protocol("tdcnet-code")));
  // A rule changed on the command line says so instead of naming the preset's source.
  Protocol changed = make_protocol("tdcnet-code");
  changed.gt_max_depth = 1.5;
  EXPECT_NE(protocol_rules(changed)[1].source.find("changed from the preset"), std::string::npos);
  EXPECT_THROW(take_rule(p, p, "colour"), MetricsError);
}

TEST(ScoringReference, TwoStepResizeTakesTheLoadersPixels) {
  // 1280 -> 320 -> 256 picks source column floor(floor(x * 1.25) * 4), not floor(x * 5).
  cv::Mat gt(720, 1280, CV_32FC1);
  for (int y = 0; y < gt.rows; ++y)
    for (int x = 0; x < gt.cols; ++x) gt.at<float>(y, x) = 0.5f + 0.0001f * x + 0.00001f * y;
  const Protocol two = make_protocol("cleargrasp-two-step");
  const Protocol one = make_protocol("cleargrasp");
  const cv::Mat a = resize_to_scoring_size(gt, two), b = resize_to_scoring_size(gt, one);
  ASSERT_EQ(a.size(), cv::Size(256, 144));
  for (int x : {1, 3, 255}) {
    const int sx = (x * 320 / 256) * 4, sy = (7 * 240 / 144) * 3;
    EXPECT_EQ(a.at<float>(7, x), gt.at<float>(sy, sx));
    EXPECT_EQ(b.at<float>(7, x), gt.at<float>(7 * 5, x * 5));
  }
  EXPECT_GT(cv::norm(a, b, cv::NORM_INF), 0.0);
  // A prediction already at the scoring size is not resized again.
  const cv::Mat small(144, 256, CV_32FC1, cv::Scalar(1.0f));
  EXPECT_EQ(resize_to_scoring_size(small, two).data, small.data);
}

// Each inconsistency names its field; a protocol read back from JSON is refused with it.
TEST(Protocol, InconsistentParametersAreRejectedByName) {
  const auto refused = [](const std::function<void(Protocol&)>& change) {
    Protocol p = make_protocol("transcg");
    change(p);
    try {
      protocol_from_json(to_json(p));
    } catch (const MetricsError& e) {
      EXPECT_NE(std::string(e.what()).find(p.invalid_reason()), std::string::npos) << e.what();
      return p.invalid_reason();
    }
    return std::string("(accepted)");
  };
  EXPECT_NE(refused([](Protocol& p) { p.gt_min_depth = 2.0; }).find("gt_min_depth = 2: above"),
            std::string::npos);
  EXPECT_NE(refused([](Protocol& p) {
              p.depth_bin_edges = {1.0, 0.5};
            }).find("depth_bin_edges"),
            std::string::npos);
  EXPECT_NE(refused([](Protocol& p) { p.score_width = 0; }).find("score_width = 0"),
            std::string::npos);
  EXPECT_NE(refused([](Protocol& p) { p.loader_height = 240; }).find("loader_width = 0"),
            std::string::npos);
  EXPECT_NE(refused([](Protocol& p) { p.valid_gt_min = -0.5; }).find("valid_gt_min = -0.5"),
            std::string::npos);
  EXPECT_NE(refused([](Protocol& p) {
              p.thresholds = {1.05, 1.0, 1.25};
            }).find("thresholds = 1:"),
            std::string::npos);
  EXPECT_NE(refused([](Protocol& p) { p.input_above_max = "wrap"; }).find("input_above_max"),
            std::string::npos);
  // NaN passes every comparison: it is refused as not a number, not taken as "no bound".
  Protocol p = make_protocol("transcg");
  p.input_max_depth = std::nan("");
  EXPECT_NE(p.invalid_reason().find("input_max_depth = nan"), std::string::npos)
      << p.invalid_reason();
}

TEST(NearestResize, FloorRuleMatchesOpenCVInterNearest) {
  std::mt19937 rng(7);
  cv::Mat src(720, 1280, CV_32FC1);
  cv::randu(src, 0.0, 2.0);
  for (const cv::Size size : {cv::Size(320, 240), cv::Size(256, 144), cv::Size(640, 360)}) {
    const cv::Mat ours = resize_nearest(src, size.width, size.height);
    cv::Mat theirs;
    cv::resize(src, theirs, size, 0, 0, cv::INTER_NEAREST);
    EXPECT_EQ(cv::norm(ours, theirs, cv::NORM_INF), 0.0) << size;
  }
  // The exact rule on a small case: 5 -> 3 columns takes floor(x * 5 / 3) = 0, 1, 3.
  const cv::Mat row = (cv::Mat_<float>(1, 5) << 10, 11, 12, 13, 14);
  const cv::Mat r = resize_nearest(row, 3, 1);
  EXPECT_EQ(r.at<float>(0), 10);
  EXPECT_EQ(r.at<float>(1), 11);
  EXPECT_EQ(r.at<float>(2), 13);
}

// A 320x240 field embedded at a larger size: the pixels nearest resizing picks
// (floor(X * W / 320), floor(Y * H / 240)) hold the field, every other pixel holds garbage. A
// resize that used another rule (e.g. pixel centres) would pick garbage and change the score.
cv::Mat embed(const cv::Mat& field, int width, int height, float garbage) {
  cv::Mat big(height, width, CV_32FC1, cv::Scalar(garbage));
  for (int y = 0; y < field.rows; ++y) {
    for (int x = 0; x < field.cols; ++x) {
      big.at<float>(y * height / field.rows, x * width / field.cols) = field.at<float>(y, x);
    }
  }
  return big;
}

TEST(NearestResize, TransCGScoresTheSameFieldAtEveryResolution) {
  cv::Mat gt(240, 320, CV_32FC1);
  cv::Mat pred(240, 320, CV_32FC1);
  cv::randu(gt, 0.25, 1.6);  // some pixels fall outside 0.3..1.5
  cv::randu(pred, 0.2, 1.7);
  cv::Mat mask(240, 320, CV_8UC1, cv::Scalar(0));
  cv::rectangle(mask, cv::Rect(60, 50, 150, 120), cv::Scalar(255), cv::FILLED);

  io::Frame frame;
  frame.id = "scene1/0/d435";
  // GT and mask at full TransCG resolution, built the same way.
  frame.gt_depth = embed(gt, 1280, 720, 5.0f);
  cv::Mat mask_f;
  mask.convertTo(mask_f, CV_32F);
  embed(mask_f, 1280, 720, 0.0f).convertTo(frame.mask, CV_8U);
  const Protocol p = make_protocol("transcg");
  const ScoringReference ref = prepare_reference(frame, p);

  std::vector<FrameScore> scores;
  for (const cv::Size size : {cv::Size(1280, 720), cv::Size(640, 360), cv::Size(320, 240)}) {
    const cv::Mat at_size = embed(pred, size.width, size.height, 9.0f);
    scores.push_back(score_frame(prediction_at_scoring_size(at_size, p, frame.id), ref, p));
  }
  ASSERT_GT(scores[0].object.pixels, 10000u);
  for (std::size_t k = 1; k < scores.size(); ++k) {
    EXPECT_EQ(scores[k].object.pixels, scores[0].object.pixels);
    EXPECT_EQ(scores[k].object.sum_squared_error, scores[0].object.sum_squared_error);
    EXPECT_EQ(scores[k].object.sum_relative_error, scores[0].object.sum_relative_error);
    EXPECT_EQ(scores[k].object.within_threshold, scores[0].object.within_threshold);
    EXPECT_EQ(scores[k].whole.sum_absolute_error, scores[0].whole.sum_absolute_error);
  }
  // And the score is that of the 320x240 field itself.
  io::Frame small = frame;
  small.gt_depth = gt;
  small.mask = mask;
  const FrameScore direct = score_frame(pred, prepare_reference(small, p), p);
  EXPECT_EQ(direct.object.sum_absolute_error, scores[0].object.sum_absolute_error);
}

}  // namespace
}  // namespace hdc::metrics
