// The DREDS and STD readers (lib/io/dreds_dataset.cpp): listing, splits, values as written,
// instance maps and meta.txt tables, the derived object mask, intrinsics and bad input.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <map>
#include <string>
#include <vector>

#include "io/atomic_file.h"
#include "io/dataset.h"
#include "io/dataset_registry.h"
#include "io/error.h"
#include "io/image.h"
#include "io/synth.h"
#include "support/test_support.h"

namespace hdc::io {
namespace {

namespace fs = std::filesystem;
using hdc::test::TempDir;

template <typename F>
IoError dreds_error(F&& f) {
  try {
    f();
  } catch (const IoError& e) {
    EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos) << e.what();
    return e;
  }
  ADD_FAILURE() << "no IoError";
  return IoError("", "");
}

bool has(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

bool same_bits(const cv::Mat& a, const cv::Mat& b) {
  if (a.size() != b.size() || a.type() != b.type()) return false;
  for (int y = 0; y < a.rows; ++y)
    if (std::memcmp(a.ptr(y), b.ptr(y), a.cols * a.elemSize()) != 0) return false;
  return true;
}

synth::SynthOptions small_options() {
  synth::SynthOptions o;
  o.seed = 5;
  o.scenes = 2;
  o.perspectives = 2;
  o.width = 64;
  o.height = 36;
  return o;
}

struct Written {
  std::vector<std::string> ids;
  std::map<std::string, Frame> frames;
};

Written write_layout(const fs::path& root, bool dreds) {
  Written w;
  const auto keep = [&](const Frame& f) { w.frames[f.id] = f; };
  w.ids = dreds ? synth::write_dreds(root, small_options(), keep).frame_ids
                : synth::write_std(root, small_options(), keep).frame_ids;
  return w;
}

std::vector<std::string> ids_of(const Dataset& d) {
  std::vector<std::string> ids;
  for (std::size_t i = 0; i < d.size(); ++i) ids.push_back(d.record(i).id);
  return ids;
}

void expect_as_written(const Frame& got, const Frame& want) {
  SCOPED_TRACE(got.id);
  EXPECT_TRUE(same_bits(got.rgb, want.rgb));
  EXPECT_TRUE(same_bits(got.raw_depth, want.raw_depth));
  EXPECT_TRUE(same_bits(got.gt_depth, want.gt_depth));
  EXPECT_TRUE(same_bits(got.instances, want.instances));
  EXPECT_TRUE(same_bits(got.mask, want.mask));
  EXPECT_EQ(got.raw_non_finite, want.raw_non_finite);
  EXPECT_EQ(got.gt_non_finite, want.gt_non_finite);
  ASSERT_EQ(got.instance_table.size(), want.instance_table.size());
  for (std::size_t k = 0; k < got.instance_table.size(); ++k) {
    EXPECT_EQ(got.instance_table[k].id, want.instance_table[k].id);
    EXPECT_EQ(got.instance_table[k].label, want.instance_table[k].label);
    EXPECT_EQ(got.instance_table[k].name, want.instance_table[k].name);
    EXPECT_EQ(got.instance_table[k].material, want.instance_table[k].material);
  }
  EXPECT_DOUBLE_EQ(got.intrinsics.fx, want.intrinsics.fx);
  EXPECT_DOUBLE_EQ(got.intrinsics.fy, want.intrinsics.fy);
  EXPECT_DOUBLE_EQ(got.intrinsics.cx, want.intrinsics.cx);
  EXPECT_DOUBLE_EQ(got.intrinsics.cy, want.intrinsics.cy);
  EXPECT_EQ(got.intrinsics.width, got.width());
  EXPECT_EQ(got.camera, want.camera);
  EXPECT_EQ(got.scene_type, want.scene_type);
}

TEST(DredsDataset, SplitsListTheirFramesInTheLoadersOrder) {
  TempDir dir;
  const Written w = write_layout(dir.path(), true);
  ASSERT_EQ(w.ids.size(), 16u);  // 4 splits x 2 scenes x 2 frames
  const std::vector<std::string> splits = {"catknown-train", "catknown-val", "catknown-test",
                                           "catnovel"};
  for (std::size_t s = 0; s < splits.size(); ++s) {
    const auto d = open_dataset({"dreds", dir.path(), splits[s], {}, {}});
    EXPECT_EQ(d->name(), "dreds");
    const std::vector<std::string> want(w.ids.begin() + 4 * s, w.ids.begin() + 4 * s + 4);
    EXPECT_EQ(ids_of(*d), want) << splits[s];
    EXPECT_EQ(d->record(0).split, splits[s]);
  }
  // Five-digit scenes numbered across the splits, four-digit frames.
  EXPECT_EQ(w.ids[0], "00000/0000");
  EXPECT_EQ(w.ids[1], "00000/0001");
  EXPECT_EQ(w.ids[4], "00002/0000");
  // Default: the CatKnown test split.
  const auto d = open_dataset({"dreds", dir.path(), {}, {}, {}});
  EXPECT_EQ(ids_of(*d), std::vector<std::string>(w.ids.begin() + 8, w.ids.begin() + 12));
  const FrameSources& s = d->record(0).sources;
  const std::string scene = (dir.path() / "DREDS-CatKnown/test/00004/0000").string();
  EXPECT_EQ(s.rgb, scene + "_color.png");
  EXPECT_EQ(s.raw_depth, scene + "_simDepthImage.exr");
  EXPECT_EQ(s.gt_depth, scene + "_depth_120.exr");
  EXPECT_EQ(s.mask, scene + "_mask.exr");
  EXPECT_EQ(s.metadata, scene + "_meta.txt");
}

TEST(DredsDataset, FramesAreBitExactAsWritten) {
  TempDir dir;
  const Written w = write_layout(dir.path(), true);
  const auto d = open_dataset({"dreds", dir.path(), "catnovel", {}, {}});
  std::size_t nan_frames = 0;
  for (std::size_t i = 0; i < d->size(); ++i) {
    const Frame f = d->load(i);
    expect_as_written(f, w.frames.at(f.id));
    nan_frames += f.gt_non_finite > 0 && f.raw_non_finite > 0;
    EXPECT_EQ(f.dataset, "dreds");
    // 446.31 at 640x360, cx = w / 2 - 0.5 there, scaled to 64x36.
    EXPECT_DOUBLE_EQ(f.intrinsics.fx, 446.31 * 64 / 640);
    EXPECT_DOUBLE_EQ(f.intrinsics.fy, 446.31 * 36 / 360);
    EXPECT_DOUBLE_EQ(f.intrinsics.cx, 319.5 * 64 / 640);
    EXPECT_DOUBLE_EQ(f.intrinsics.cy, 179.5 * 36 / 360);
    // The background (id 255) is no instance; the mask is the transparent + specular ones.
    EXPECT_GT(cv::countNonZero(f.instances == 255), 0);
    EXPECT_GT(cv::countNonZero(f.mask), 0);
    ASSERT_FALSE(f.instance_table.empty());
    EXPECT_FALSE(f.instance_table[0].name.empty());
  }
  EXPECT_EQ(nan_frames, 2u);  // odd frames store NaN GT / +Inf input where there is no depth
  // Without RGB the rest is the same.
  const Frame f = d->load(std::size_t{0}, LoadParts{.rgb = false});
  EXPECT_TRUE(f.rgb.empty());
  EXPECT_TRUE(same_bits(f.gt_depth, w.frames.at(f.id).gt_depth));
}

TEST(StdDataset, SplitsGtFilesShortMetaAndIntrinsics) {
  TempDir dir;
  const Written w = write_layout(dir.path(), false);
  ASSERT_EQ(w.ids.size(), 8u);
  EXPECT_EQ(w.ids[0], "test_0/0000");
  EXPECT_EQ(w.ids[4], "test_novel_0-1/0000");
  const auto known = open_dataset({"std", dir.path(), {}, {}, {}});  // default: catknown
  EXPECT_EQ(ids_of(*known), std::vector<std::string>(w.ids.begin(), w.ids.begin() + 4));
  EXPECT_TRUE(known->record(0).sources.gt_depth.ends_with("test_0/0000_gt_depth.exr"));
  EXPECT_TRUE(known->record(0).sources.raw_depth.ends_with("test_0/0000_depth_415.exr"));
  EXPECT_TRUE(known->record(0).sources.mask.ends_with("test_0/0000_mask.png"));
  const auto novel = open_dataset({"std", dir.path(), "catnovel", {}, {}});
  EXPECT_EQ(ids_of(*novel), std::vector<std::string>(w.ids.begin() + 4, w.ids.end()));
  EXPECT_TRUE(novel->record(0).sources.gt_depth.ends_with("0000_depth_0.exr"));
  for (const Dataset* d : {known.get(), novel.get()})
    for (std::size_t i = 0; i < d->size(); ++i) {
      const Frame f = d->load(i);
      expect_as_written(f, w.frames.at(f.id));
      EXPECT_EQ(f.camera, "d415");
      EXPECT_DOUBLE_EQ(f.intrinsics.fx, 918.295227050781 * 64 / 1280);
      EXPECT_DOUBLE_EQ(f.intrinsics.fy, 917.5439453125 * 36 / 720);
      EXPECT_DOUBLE_EQ(f.intrinsics.cx, 639.5 * 64 / 1280);
      for (const Instance& inst : f.instance_table) EXPECT_TRUE(inst.name.empty());  // short form
    }
}

// A hand-made DREDS frame: a 4x1 instance map (ids stored as R = value), meta.txt as given.
void write_hand_frame(const fs::path& scene_dir, const std::string& prefix,
                      const std::vector<float>& mask_r, const std::string& meta) {
  const int n = static_cast<int>(mask_r.size());
  const std::string stem = (scene_dir / prefix).string();
  write_rgb(stem + "_color.png", cv::Mat(1, n, CV_8UC3, cv::Scalar(10, 20, 30)));
  write_depth_exr(stem + "_simDepthImage.exr", cv::Mat(1, n, CV_32FC1, cv::Scalar(0.5)));
  write_depth_exr(stem + "_depth_120.exr", cv::Mat(1, n, CV_32FC1, cv::Scalar(0.75)));
  cv::Mat stored(1, n, CV_32FC3, cv::Scalar(0, 0, 0));
  for (int x = 0; x < n; ++x) stored.at<cv::Vec3f>(0, x)[0] = mask_r[x];
  write_exr_rgb(stem + "_mask.exr", stored);
  write_file_atomically(stem + "_meta.txt", meta);
}

const char kFullLine2[] = "2 1 cat_a obj_two 0.25 2 0 0 0 1 0.1 0.2 0.3 \n";
const char kFullLine3[] = "3 4 cat_b obj_three 1.5 3 0 0 0 1 0.1 0.2 0.3 \n";

TEST(DredsDataset, MaskExrIdIsTheLoadersTruncatedFloatProduct) {
  TempDir dir;
  const fs::path scene = dir / "DREDS-CatKnown/test/00007";
  // 3/255 as float32 times 255 is exactly 3; the float just below it gives 2.9999998 -> 2.
  const float three = 3.0f / 255.0f;
  const float below = std::nextafter(three, 0.0f);
  ASSERT_EQ(below * 255.0f, 2.9999998f);
  write_hand_frame(scene, "0000", {below, three, 1.0f, 0.0f},
                   std::string(kFullLine2) + kFullLine3 + "5 2 1\n");
  const auto d = open_dataset({"dreds", dir.path(), "catknown-test", {}, {}});
  const Frame f = d->load(std::size_t{0});
  ASSERT_EQ(f.instances.type(), CV_32SC1);
  EXPECT_EQ(f.instances.at<int>(0, 0), 2);
  EXPECT_EQ(f.instances.at<int>(0, 1), 3);
  EXPECT_EQ(f.instances.at<int>(0, 2), 255);
  EXPECT_EQ(f.instances.at<int>(0, 3), 0);
  // Instance 2 is transparent, 3 specular: both in the mask; 255 and 0 are no instance.
  EXPECT_EQ(f.mask.at<std::uint8_t>(0, 0), 255);
  EXPECT_EQ(f.mask.at<std::uint8_t>(0, 1), 255);
  EXPECT_EQ(f.mask.at<std::uint8_t>(0, 2), 0);
  EXPECT_EQ(f.mask.at<std::uint8_t>(0, 3), 0);
  ASSERT_EQ(f.instance_table.size(), 3u);
  EXPECT_EQ(f.instance_table[0].name, "obj_two");
  EXPECT_EQ(f.instance_table[0].label, 1);
  EXPECT_EQ(f.instance_table[1].material, InstanceMaterial::kSpecular);
  EXPECT_EQ(f.instance_table[2].id, 5);  // the short form: index label material
  EXPECT_EQ(f.instance_table[2].material, InstanceMaterial::kDiffuse);
  EXPECT_TRUE(f.instance_table[2].name.empty());
  EXPECT_EQ(f.gt_depth.at<float>(0, 0), 0.75f);
  EXPECT_EQ(f.raw_depth.at<float>(0, 0), 0.5f);
}

TEST(DredsDataset, MaskFollowsMaterialsOfShortLines) {
  TempDir dir;
  const fs::path scene = dir / "DREDS-CatNovel/00001";
  const auto id = [](int i) { return static_cast<float>(i) / 255.0f; };
  // 1 diffuse (code 0), 2 diffuse (code 1), 3 transparent, 4 specular; 6 is not listed.
  write_hand_frame(scene, "0000", {id(1), id(2), id(3), id(4), id(6)},
                   "1 0 0\n2 0 1\n3 0 2\n4 0 3\n");
  const Frame f = open_dataset({"dreds", dir.path(), "catnovel", {}, {}})->load(std::size_t{0});
  const std::vector<std::uint8_t> want = {0, 0, 255, 255, 0};
  for (int x = 0; x < 5; ++x) EXPECT_EQ(f.mask.at<std::uint8_t>(0, x), want[x]) << x;
  EXPECT_EQ(f.instance_table[0].material, InstanceMaterial::kDiffuse);
  EXPECT_EQ(f.instance_table[1].material, InstanceMaterial::kDiffuse);
  EXPECT_EQ(f.instance_table[2].material, InstanceMaterial::kTransparent);
}

TEST(DredsDataset, OrderIsTheSortedColourPathsAndHiddenNamesAreSkipped) {
  TempDir dir;
  const fs::path split = dir / "DREDS-CatKnown/val";
  for (const char* scene : {"01162", "01170", ".hidden"})
    for (const char* prefix : {"0001", "0001-x", ".0000"})
      write_hand_frame(split / scene, prefix, {1.0f}, "");
  const auto d = open_dataset({"dreds", dir.path(), "catknown-val", {}, {}});
  // "0001-x_color.png" sorts before "0001_color.png" ('-' < '_').
  EXPECT_EQ(ids_of(*d),
            (std::vector<std::string>{"01162/0001-x", "01162/0001", "01170/0001-x", "01170/0001"}));
  const Frame f = d->load(std::size_t{0});
  EXPECT_TRUE(f.instance_table.empty());  // an empty meta.txt: no instances, empty mask
  EXPECT_EQ(cv::countNonZero(f.mask), 0);
}

TEST(DredsDataset, EveryMissingFileIsAnErrorNamingIt) {
  for (const char* suffix :
       {"_color.png", "_simDepthImage.exr", "_depth_120.exr", "_mask.exr", "_meta.txt"}) {
    SCOPED_TRACE(suffix);
    TempDir dir;
    const fs::path scene = dir / "DREDS-CatKnown/train/00001";
    write_hand_frame(scene, "0000", {1.0f}, kFullLine2);
    const fs::path gone = scene / (std::string("0000") + suffix);
    fs::remove(gone);
    const auto d = open_dataset({"dreds", dir.path(), "catknown-train", {}, {}});
    ASSERT_EQ(d->size(), 1u);  // still listed: its other files are there
    const IoError e = dreds_error([&] { d->load(std::size_t{0}); });
    EXPECT_EQ(e.file(), gone.string()) << e.what();
    EXPECT_EQ(e.frame_id(), "00001/0000");
  }
}

TEST(DredsDataset, MalformedMetaLinesAreErrorsNamingFileAndField) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"2 1 2 7\n", ""},                               // 4 fields
      {"2 1 a b 0.5 2 0 0 0 1 0 0\n", ""},             // 12 fields
      {"\n", ""},                                      // blank line
      {"x 1 2\n", "index"},                            // not an integer
      {"2 1.5 2\n", "label"},                          //
      {"2 1 7\n", "material"},                         // unknown material
      {"2 1 a b s 2 0 0 0 1 0 0 0\n", "scale"},        // not a number
      {"2 1 a b 1 2 0 0 0 1 0 0 z\n", "tz"},           //
      {std::string(kFullLine2) + "2 5 3\n", "index"},  // index listed twice
  };
  for (const auto& [meta, field] : cases) {
    SCOPED_TRACE(meta);
    TempDir dir;
    const fs::path scene = dir / "DREDS-CatKnown/test/00000";
    write_hand_frame(scene, "0000", {1.0f}, meta);
    const auto d = open_dataset({"dreds", dir.path(), {}, {}, {}});
    const IoError e = dreds_error([&] { d->load(std::size_t{0}); });
    EXPECT_EQ(e.file(), (scene / "0000_meta.txt").string()) << e.what();
    EXPECT_EQ(e.field(), field) << e.what();
    EXPECT_TRUE(has(e.what(), "line ")) << e.what();
  }
}

TEST(DredsDataset, BadInstanceMapsAreErrors) {
  TempDir dir;
  const fs::path scene = dir / "DREDS-CatKnown/test/00000";
  write_hand_frame(scene, "0000", {std::numeric_limits<float>::quiet_NaN()}, "");
  const auto d = open_dataset({"dreds", dir.path(), {}, {}, {}});
  IoError e = dreds_error([&] { d->load(std::size_t{0}); });
  EXPECT_EQ(e.file(), (scene / "0000_mask.exr").string());
  // STD: a colour mask.png is not an id image.
  TempDir std_dir;
  const fs::path std_scene = std_dir / "STD-CatKnown/test_0";
  const std::string stem = (std_scene / "0000").string();
  write_rgb(stem + "_color.png", cv::Mat(1, 1, CV_8UC3, cv::Scalar(1, 2, 3)));
  write_depth_exr(stem + "_depth_415.exr", cv::Mat(1, 1, CV_32FC1, cv::Scalar(0.5)));
  write_depth_exr(stem + "_gt_depth.exr", cv::Mat(1, 1, CV_32FC1, cv::Scalar(0.5)));
  write_rgb(stem + "_mask.png", cv::Mat(1, 1, CV_8UC3, cv::Scalar(1, 2, 3)));
  write_file_atomically(stem + "_meta.txt", "1 0 2\n");
  const auto s = open_dataset({"std", std_dir.path(), {}, {}, {}});
  e = dreds_error([&] { s->load(std::size_t{0}); });
  EXPECT_EQ(e.file(), stem + "_mask.png") << e.what();
  // Both GT names for one frame: ambiguous, refused at open.
  write_depth_exr(stem + "_depth_0.exr", cv::Mat(1, 1, CV_32FC1, cv::Scalar(0.5)));
  e = dreds_error([&] { open_dataset({"std", std_dir.path(), {}, {}, {}}); });
  EXPECT_EQ(e.file(), stem + "_gt_depth.exr") << e.what();
  EXPECT_TRUE(has(e.what(), stem + "_depth_0.exr")) << e.what();
  EXPECT_TRUE(has(e.what(), "ambiguous")) << e.what();
}

TEST(DredsDataset, MaskExrWithIntegerSamplesIsAnError) {
  TempDir dir;
  const fs::path scene = dir / "DREDS-CatKnown/test/00000";
  write_hand_frame(scene, "0000", {1.0f}, "");
  // An 8-bit image under the mask's name: not id / 255 floats.
  fs::remove(scene / "0000_mask.exr");
  write_mask(scene / "m.png", cv::Mat(1, 1, CV_8UC1, cv::Scalar(1)));
  fs::rename(scene / "m.png", scene / "0000_mask.exr");
  const auto d = open_dataset({"dreds", dir.path(), {}, {}, {}});
  const IoError e = dreds_error([&] { d->load(std::size_t{0}); });
  EXPECT_EQ(e.file(), (scene / "0000_mask.exr").string()) << e.what();
}

TEST(DredsDataset, EmptyOrMissingSelectionIsAnError) {
  TempDir dir;
  IoError e = dreds_error([&] { open_dataset({"dreds", dir / "nope", {}, {}, {}}); });
  EXPECT_EQ(e.file(), (dir / "nope").string());
  e = dreds_error([&] { open_dataset({"dreds", dir.path(), "catnovel", {}, {}}); });
  EXPECT_EQ(e.file(), (dir / "DREDS-CatNovel").string());
  EXPECT_TRUE(has(e.what(), "split folder not found")) << e.what();
  fs::create_directories(dir / "DREDS-CatNovel/00029");
  write_file_atomically(dir / "DREDS-CatNovel/00029/notes.txt", "x");
  e = dreds_error([&] { open_dataset({"dreds", dir.path(), "catnovel", {}, {}}); });
  EXPECT_EQ(e.file(), (dir / "DREDS-CatNovel").string());
  EXPECT_TRUE(has(e.what(), "selection holds no frames")) << e.what();
  e = dreds_error([&] { open_dataset({"std", dir.path(), "catnovel", {}, {}}); });
  EXPECT_EQ(e.file(), (dir / "STD-CatNovel").string());
}

TEST(DredsRegistry, BothReadersDeclareTheirSplits) {
  const DatasetReaderInfo& dreds = find_dataset_reader("dreds");
  EXPECT_EQ(dreds.display_name, "DREDS");
  EXPECT_EQ(dreds.default_protocol, "dreds-code");
  ASSERT_EQ(dreds.options.size(), 1u);
  const ReaderOption* split = find_option(dreds, DatasetOption::kSplit);
  ASSERT_NE(split, nullptr);
  EXPECT_EQ(split->values, (std::vector<std::string>{"catknown-train", "catknown-val",
                                                     "catknown-test", "catnovel"}));
  EXPECT_EQ(split->default_value, "catknown-test");
  EXPECT_TRUE(dreds.frames.mask && !dreds.frames.intrinsics && !dreds.frames.objects);
  EXPECT_EQ(dreds.gt_normals.path, nullptr);

  const DatasetReaderInfo& std_reader = find_dataset_reader("std");
  EXPECT_EQ(std_reader.display_name, "STD");
  const ReaderOption* std_split = find_option(std_reader, DatasetOption::kSplit);
  ASSERT_NE(std_split, nullptr);
  EXPECT_EQ(std_split->values, (std::vector<std::string>{"catknown", "catnovel"}));
  EXPECT_EQ(std_split->default_value, "catknown");

  TempDir dir;
  IoError e = dreds_error([&] { open_dataset({"dreds", dir.path(), {}, "d415", {}}); });
  EXPECT_TRUE(has(e.what(), "--camera d415: the dreds reader takes no --camera option"))
      << e.what();
  e = dreds_error([&] { open_dataset({"std", dir.path(), {}, {}, {"STD-CatKnown"}}); });
  EXPECT_TRUE(has(e.what(), "the std reader takes no --subset option")) << e.what();
  e = dreds_error([&] { open_dataset({"dreds", dir.path(), "test", {}, {}}); });
  EXPECT_TRUE(has(e.what(), "test")) << e.what();
}

}  // namespace
}  // namespace hdc::io
