// Error-map panels on synthetic frames: layout and size, one colour scale shared across methods,
// known errors map to the stated colours, invalid pixels grey, PNG output; and frame selection.
#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include "read_png_bgr.h"
#include "reports/error.h"
#include "reports/error_map.h"
#include "support/test_support.h"

using namespace hdc::reports;

namespace {

// 64x48 frame: GT ramp 0.4..1.2 m, a square object mask, raw depth with a hole.
hdc::io::Frame synthetic_frame() {
  hdc::io::Frame f;
  f.id = "scene1/0/d435";
  const int w = 64, h = 48;
  f.rgb = cv::Mat(h, w, CV_8UC3, cv::Scalar(200, 100, 50));  // R, G, B
  f.gt_depth.create(h, w, CV_32FC1);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) f.gt_depth.at<float>(y, x) = 0.4f + 0.8f * x / (w - 1);
  f.raw_depth = f.gt_depth.clone();
  f.raw_depth(cv::Rect(20, 10, 20, 20)).setTo(0.0f);
  f.gt_depth.at<float>(40, 5) = 0.0f;  // a pixel with no GT
  f.mask = cv::Mat::zeros(h, w, CV_8UC1);
  f.mask(cv::Rect(16, 8, 28, 28)).setTo(255);
  return f;
}

cv::Vec3b lut_colour(int colormap, int level) {
  cv::Mat one(1, 1, CV_8UC1, cv::Scalar(level)), out;
  cv::applyColorMap(one, out, colormap);
  return out.at<cv::Vec3b>(0, 0);
}

cv::Vec3b at(const cv::Mat& panel, const cv::Rect& tile, int x, int y) {
  return panel.at<cv::Vec3b>(tile.y + y, tile.x + x);
}

}  // namespace

TEST(ReportsErrorMap, PanelLayoutAndSize) {
  const auto frame = synthetic_frame();
  const ErrorMapStyle style;
  const cv::Mat panel = render_error_panel(frame, frame.gt_depth.clone(), style);
  const ErrorPanelLayout layout = error_panel_layout(frame.gt_depth.size());
  EXPECT_EQ(panel.type(), CV_8UC3);
  EXPECT_EQ(panel.size(), layout.panel);
  EXPECT_EQ(panel.cols, 5 * 64);
  EXPECT_GT(panel.rows, 48);
  for (int i = 0; i < 5; ++i) EXPECT_EQ(layout.tiles[i].size(), cv::Size(64, 48));
  // RGB tile shows the frame's colour in BGR order.
  EXPECT_EQ(at(panel, layout.tiles[0], 2, 2), cv::Vec3b(50, 100, 200));
}

TEST(ReportsErrorMap, DepthScaleIsSharedAcrossTilesAndMethods) {
  const auto frame = synthetic_frame();
  const ErrorMapStyle style;
  const ErrorPanelLayout layout = error_panel_layout(frame.gt_depth.size());
  cv::Mat pred_a = frame.gt_depth.clone();
  cv::Mat pred_b = frame.gt_depth.clone() * 1.1f;  // another method, other errors
  pred_a.at<float>(40, 5) = 0.8f;
  pred_b.at<float>(40, 5) = 0.8f;
  pred_a.at<float>(3, 60) = 1.0f;
  pred_b.at<float>(3, 60) = 1.0f;
  const cv::Mat a = render_error_panel(frame, pred_a, style);
  const cv::Mat b = render_error_panel(frame, pred_b, style);
  // Same depth -> same colour in both methods' prediction tiles.
  EXPECT_EQ(at(a, layout.tiles[2], 5, 40), at(b, layout.tiles[2], 5, 40));
  EXPECT_EQ(at(a, layout.tiles[2], 60, 3), at(b, layout.tiles[2], 60, 3));
  // ... and the same colour as the GT tile where GT has that depth (shared scale).
  const int x_gt = 60;  // GT there is 0.4 + 0.8 * 60 / 63
  const float d = frame.gt_depth.at<float>(3, x_gt);
  EXPECT_EQ(at(a, layout.tiles[3], x_gt, 3), depth_colour(d, style));
  EXPECT_EQ(at(a, layout.tiles[2], x_gt, 3), depth_colour(1.0, style));
  // Depth colours are the stated colormap over [0.3, 1.5]: the ends of the scale.
  EXPECT_EQ(depth_colour(0.3, style), lut_colour(cv::COLORMAP_VIRIDIS, 0));
  EXPECT_EQ(depth_colour(1.5, style), lut_colour(cv::COLORMAP_VIRIDIS, 255));
  EXPECT_EQ(depth_colour(0.903, style), lut_colour(cv::COLORMAP_VIRIDIS, 128));  // 128.1 -> 128
  EXPECT_EQ(depth_colour(3.0, style), lut_colour(cv::COLORMAP_VIRIDIS, 255));    // clamped
  // The GT tiles are identical: GT does not depend on the method.
  EXPECT_EQ(cv::norm(a(layout.tiles[3]), b(layout.tiles[3]), cv::NORM_INF), 0.0);
}

TEST(ReportsErrorMap, KnownErrorsHaveTheStatedColours) {
  const auto frame = synthetic_frame();
  const ErrorMapStyle style;  // error scale 0 .. 0.1 m, inferno
  const ErrorPanelLayout layout = error_panel_layout(frame.gt_depth.size());
  cv::Mat pred = frame.gt_depth.clone();
  pred.at<float>(4, 4) += 0.0502f;  // just over half scale: level round(128.01) = 128
  pred.at<float>(4, 50) -= 0.1f;    // full scale
  pred.at<float>(30, 60) += 0.5f;   // beyond: clamped
  pred.at<float>(44, 60) = NAN;     // no prediction
  const cv::Mat panel = render_error_panel(frame, pred, style);
  const cv::Rect error_tile = layout.tiles[4];
  EXPECT_EQ(at(panel, error_tile, 2, 2), lut_colour(cv::COLORMAP_INFERNO, 0));
  EXPECT_EQ(at(panel, error_tile, 4, 4), lut_colour(cv::COLORMAP_INFERNO, 128));
  EXPECT_EQ(at(panel, error_tile, 50, 4), lut_colour(cv::COLORMAP_INFERNO, 255));
  EXPECT_EQ(at(panel, error_tile, 60, 30), lut_colour(cv::COLORMAP_INFERNO, 255));
  EXPECT_EQ(error_colour(0.0502, style), lut_colour(cv::COLORMAP_INFERNO, 128));
  // Invalid: no prediction, no GT (error and GT tiles), raw-depth hole.
  const cv::Vec3b grey(128, 128, 128);
  EXPECT_EQ(at(panel, error_tile, 60, 44), grey);
  EXPECT_EQ(at(panel, layout.tiles[2], 60, 44), grey);
  EXPECT_EQ(at(panel, error_tile, 5, 40), grey);
  EXPECT_EQ(at(panel, layout.tiles[3], 5, 40), grey);
  EXPECT_EQ(at(panel, layout.tiles[1], 30, 20), grey);
  // Mask outline drawn (white) on the object's border, in every tile.
  for (int i = 1; i < 5; ++i)
    EXPECT_EQ(at(panel, layout.tiles[i], 16, 20), cv::Vec3b(255, 255, 255));
  // Colorbars: the error bar runs from the scale's low to its high colour.
  const cv::Rect bar = layout.error_bar;
  EXPECT_EQ(panel.at<cv::Vec3b>(bar.y + bar.height / 2, bar.x),
            lut_colour(cv::COLORMAP_INFERNO, 0));
  EXPECT_EQ(panel.at<cv::Vec3b>(bar.y + bar.height / 2, bar.x + bar.width - 1),
            lut_colour(cv::COLORMAP_INFERNO, 255));
  // Tick labels and units are drawn below the bars (dark text pixels on the white footer).
  cv::Mat footer =
      panel(cv::Rect(0, bar.y + bar.height + 1, panel.cols, panel.rows - bar.y - bar.height - 1));
  cv::Mat grey_footer;
  cv::cvtColor(footer, grey_footer, cv::COLOR_BGR2GRAY);
  EXPECT_GT(cv::countNonZero(grey_footer < 128), 20);
}

TEST(ReportsErrorMap, WritesPngAndRejectsMismatchedInput) {
  hdc::test::TempDir temp;
  const auto frame = synthetic_frame();
  const cv::Mat panel = render_error_panel(frame, frame.gt_depth.clone(), {});
  write_png(temp / "a/panel.png", panel);
  const cv::Mat back = hdc::test::read_png_bgr(temp / "a/panel.png");
  ASSERT_FALSE(back.empty());
  EXPECT_EQ(cv::norm(back, panel, cv::NORM_INF), 0.0);
  EXPECT_THROW(render_error_panel(frame, cv::Mat(10, 10, CV_32FC1, 1.0f), {}), ReportsError);
  ErrorMapStyle bad;
  bad.depth_max_m = bad.depth_min_m;
  EXPECT_THROW(render_error_panel(frame, frame.gt_depth, bad), ReportsError);
  try {
    render_error_panel(frame, cv::Mat(48, 64, CV_8UC1), {});
  } catch (const ReportsError& e) {
    EXPECT_NE(std::string(e.what()).find("scene1/0/d435"), std::string::npos) << e.what();
  }
}

TEST(ReportsErrorMap, SelectsWorstFramesAndFixedFramesShared) {
  std::vector<PerFrameRow> rows;
  auto add = [&](const std::string& method, const std::string& id, double rmse,
                 long long px = 100) {
    PerFrameRow r;
    r.method = method;
    r.frame_id = id;
    r.pixels = px;
    r.values.fill(px ? rmse : NAN);
    rows.push_back(r);
  };
  for (int i = 0; i < 10; ++i) {
    std::string id = "f";
    id += std::to_string(i);
    add("A", id, 0.01 * i);
    add("B", id, 0.01 * (9 - i));
  }
  add("A", "f10", 0, 0);  // empty mask: never selected
  add("B", "f10", 0, 0);
  add("A", "f11", 0.5);  // only A scored it: not a fixed candidate
  const ErrorMapSelection s = select_error_map_frames(rows, 2, 3);
  ASSERT_EQ(s.fixed.size(), 3u);
  // Common scored ids sorted: f0..f9; slice centres 10/6, 30/6, 50/6 -> indices 1, 5, 8.
  EXPECT_EQ(s.fixed, (std::vector<std::string>{"f1", "f5", "f8"}));
  EXPECT_EQ(s.by_method.at("A"), (std::vector<std::string>{"f11", "f9", "f1", "f5", "f8"}));
  EXPECT_EQ(s.by_method.at("B"), (std::vector<std::string>{"f0", "f1", "f5", "f8"}));
  EXPECT_EQ(error_map_file_name("HDCNet", "scene1/0/d435"), "HDCNet__scene1_0_d435.png");
  EXPECT_EQ(error_map_file_name("a b/c", "x"), "a-b-c__x.png");
}

TEST(ReportsErrorMap, WritesTheSelectedGallery) {
  hdc::test::TempDir temp;
  std::vector<PerFrameRow> rows;
  for (const char* method : {"HDCNet", "TDCNet"})
    for (int i = 0; i < 4; ++i) {
      PerFrameRow r;
      r.method = method;
      r.frame_id = "scene" + std::to_string(i) + "/0/d435";
      r.pixels = 10;
      r.values.fill(0.01 * (i + 1));
      rows.push_back(r);
    }
  const ErrorMapSelection selection = select_error_map_frames(rows, 1, 2);
  std::vector<std::string> loaded;
  const auto files = write_error_gallery(
      selection, rows,
      [&](const std::string& method, const std::string& id) {
        loaded.push_back(method + " " + id);
        PanelInput input{synthetic_frame(), {}};
        input.frame.id = id;
        input.prediction = input.frame.gt_depth + 0.01f;
        return input;
      },
      temp / "error_maps");
  // Fixed frames: slice centres of 4 sorted ids -> scene1, scene3. Per method: the worst frame
  // (scene3), then the fixed ones not yet listed (scene1).
  EXPECT_EQ(selection.fixed, (std::vector<std::string>{"scene1/0/d435", "scene3/0/d435"}));
  ASSERT_EQ(files.size(), 4u);
  EXPECT_EQ(loaded.front(), "HDCNet scene3/0/d435");
  EXPECT_EQ(files.front(), temp / "error_maps" / "HDCNet__scene3_0_d435.png");
  for (const auto& f : files) {
    const cv::Mat image = hdc::test::read_png_bgr(f);
    ASSERT_FALSE(image.empty()) << f;
    EXPECT_EQ(image.size(), error_panel_layout({64, 48}).panel);
  }
}
