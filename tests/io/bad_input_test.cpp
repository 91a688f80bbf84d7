// Every kind of bad input gives an IoError whose one-line message names the file at fault.
#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>

#include "io/dataset.h"
#include "io/error.h"
#include "io/image.h"
#include "io/load_policy.h"
#include "io/npy.h"
#include "io/png_libpng.h"
#include "io/synth.h"
#include "support/json_files.h"
#include "support/test_support.h"

namespace hdc::io {
namespace {

namespace fs = std::filesystem;
using hdc::test::TempDir;
using nlohmann::json;

template <typename F>
void expect_error(F&& f, const fs::path& file, const std::string& what) {
  try {
    f();
    ADD_FAILURE() << "no IoError; expected one naming " << file;
  } catch (const IoError& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find(file.string()), std::string::npos)
        << "message does not name " << file << ": " << message;
    EXPECT_NE(message.find(what), std::string::npos) << "expected '" << what << "' in: " << message;
    EXPECT_EQ(message.find('\n'), std::string::npos) << message;
  }
}

void truncate_file(const fs::path& p, double keep) {
  std::ifstream in(p, std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  in.close();
  std::ofstream(p, std::ios::binary | std::ios::trunc)
      << bytes.substr(0, static_cast<std::size_t>(bytes.size() * keep));
}

using test::read_json_file;
using test::write_json_file;

class TransCgBadInput : public ::testing::Test {
 protected:
  void SetUp() override {
    synth::SynthOptions options;
    options.scenes = 3;
    options.perspectives = 1;
    options.width = 96;
    options.height = 54;
    synth::write_transcg(dir.path(), options);
  }
  std::unique_ptr<Dataset> open(const std::string& split = "all",
                                const std::string& camera = "both") const {
    return open_dataset({"transcg", dir.path(), split, camera, {}});
  }
  TempDir dir;
};

TEST_F(TransCgBadInput, MissingOrMalformedRootMetadata) {
  const fs::path meta = dir / "metadata.json";
  json j = read_json_file(meta);
  j.erase("test");
  write_json_file(meta, j);
  expect_error([&] { open("test"); }, meta, "missing key 'test'");
  expect_error([&] { open("all"); }, meta, "missing key 'test'");
  EXPECT_EQ(open("train")->size(), 4u);  // the train list is still there
  std::ofstream(meta) << "{\"train\": [1, 2,";
  expect_error([&] { open(); }, meta, "malformed JSON");
  fs::remove(meta);
  expect_error([&] { open(); }, meta, "not found");
}

TEST_F(TransCgBadInput, BadSceneIdsAndUnknownOptions) {
  const fs::path meta = dir / "metadata.json";
  json j = read_json_file(meta);
  j["test"] = json::array({"3"});  // digit strings are accepted as scene ids
  write_json_file(meta, j);
  EXPECT_EQ(open("test")->size(), 2u);
  j["test"] = json::array({"three"});
  write_json_file(meta, j);
  expect_error([&] { open("test"); }, meta, "scene id");
  j["test"] = json::array({-3});
  write_json_file(meta, j);
  expect_error([&] { open("test"); }, meta, "scene id");
  // A wrong option is no fault of metadata.json: the message names the dataset folder and lists
  // the valid names.
  expect_error([&] { open("validation"); }, dir.path(),
               "unknown TransCG split 'validation' (the splits are train, test and all)");
  expect_error([&] { open("train", "kinect"); }, dir.path(), "unknown TransCG camera 'kinect'");
  try {
    open("validation");
  } catch (const IoError& e) {
    EXPECT_EQ(std::string(e.what()).find("metadata.json"), std::string::npos) << e.what();
  }
}

TEST_F(TransCgBadInput, EmptySplitAndEmptySelection) {
  const fs::path meta = dir / "metadata.json";
  json j = read_json_file(meta);
  j["test"] = json::array();
  write_json_file(meta, j);
  expect_error([&] { open("test"); }, meta, "lists no scenes");
  for (int s = 1; s <= 3; ++s) {
    const fs::path scene_meta = dir / ("scene" + std::to_string(s)) / "metadata.json";
    json m = read_json_file(scene_meta);
    m["L515_valid_perspective_list"] = json::array();
    write_json_file(scene_meta, m);
  }
  expect_error([&] { open("train", "l515"); }, meta, "selection is empty");
  EXPECT_EQ(open("train", "d435")->size(), 2u);
}

TEST_F(TransCgBadInput, SceneMetadataProblems) {
  const fs::path scene_meta = dir / "scene2" / "metadata.json";
  json m = read_json_file(scene_meta);
  m.erase("D435_valid_perspective_list");
  write_json_file(scene_meta, m);
  expect_error([&] { open(); }, scene_meta, "missing key 'D435_valid_perspective_list'");
  m = read_json_file(scene_meta);
  m["D435_valid_perspective_list"] = {0};
  m.erase("type");
  write_json_file(scene_meta, m);
  expect_error([&] { open(); }, scene_meta, "missing key 'type'");
  m["type"] = "messy";
  write_json_file(scene_meta, m);
  expect_error([&] { open(); }, scene_meta, "'type' must be");
  m["type"] = "isolated";
  m["D435_valid_perspective_list"] = {"../../etc"};
  write_json_file(scene_meta, m);
  expect_error([&] { open(); }, scene_meta, "invalid perspective id");
  fs::remove(scene_meta);
  expect_error([&] { open(); }, scene_meta, "not found");
}

TEST_F(TransCgBadInput, IntrinsicsOfWrongShapeOrType) {
  const fs::path k = dir / "camera_intrinsics" / "1-camIntrinsics-D435.npy";
  const float six[6] = {900, 0, 640, 0, 900, 360};
  write_npy(k, {2, 3}, six);
  expect_error([&] { open(); }, k, "3x3");
  const float nine[9] = {900, 0, 640, 0, 900, 360, 0, 0, 1};
  write_npy(k, {9}, nine);
  expect_error([&] { open(); }, k, "3x3");
  // An int64 matrix: same header layout, dtype '<i8'.
  const double k64[9] = {900, 0, 640, 0, 900, 360, 0, 0, 1};
  write_npy_f64(k, {3, 3}, k64);
  {
    std::fstream f(k, std::ios::in | std::ios::out | std::ios::binary);
    std::string bytes((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
    bytes.replace(bytes.find("<f8"), 3, "<i8");
    f.seekp(0);
    f << bytes;
  }
  expect_error([&] { open(); }, k, "unsupported .npy dtype '<i8'");
  const float bad[9] = {-900, 0, 640, 0, 900, 360, 0, 0, 1};
  write_npy(k, {3, 3}, bad);
  expect_error([&] { open(); }, k, "invalid intrinsics");
  write_npy(k, {3, 3}, nine);
  truncate_file(k, 0.9);
  expect_error([&] { open(); }, k, "truncated");
  fs::remove(k);
  expect_error([&] { open(); }, k, "not found");
  EXPECT_EQ(open("all", "l515")->size(), 3u) << "the L515 selection does not need the D435 file";
}

TEST_F(TransCgBadInput, BrokenImagesAreNamedWithTheFrame) {
  const auto dataset = open();
  const fs::path folder = dir / "scene1" / "0";
  truncate_file(folder / "depth1.png", 0.5);
  expect_error([&] { dataset->load("scene1/0/d435"); }, folder / "depth1.png", "scene1/0/d435");
  hdc::io::write_png(folder / "depth2-gt.png", cv::Mat(54, 96, CV_8UC1, cv::Scalar(100)));
  expect_error([&] { dataset->load("scene1/0/l515"); }, folder / "depth2-gt.png",
               "8-bit image where 16-bit depth is expected");
  const fs::path f3 = dir / "scene3" / "0";
  hdc::io::write_png(f3 / "depth1.png", cv::Mat(50, 96, CV_16UC1, cv::Scalar(700)));
  expect_error([&] { dataset->load("scene3/0/d435"); }, f3 / "depth1.png",
               "raw depth is 96x50 but the RGB image");
  hdc::io::write_png(f3 / "depth2-gt-mask.png", cv::Mat(54, 95, CV_8UC1, cv::Scalar(1)));
  expect_error([&] { dataset->load("scene3/0/l515"); }, f3 / "depth2-gt-mask.png", "mask is 95x54");
  const fs::path f2 = dir / "scene2" / "0";
  fs::remove(f2 / "rgb1.png");
  expect_error([&] { dataset->load("scene2/0/d435"); }, f2 / "rgb1.png", "not found");
  expect_error([&] { dataset->load("scene9/0/d435"); }, "transcg", "no frame with this id");

  // Skip semantics: the broken frames are counted with their messages, the rest load.
  SkipLog log;
  std::size_t loaded = 0;
  for (std::size_t i = 0; i < dataset->size(); ++i)
    if (load_frame(*dataset, i, OnError::kSkip, &log)) ++loaded;
  EXPECT_EQ(loaded, 1u);
  ASSERT_EQ(log.count(), 5u);
  const auto entries = log.entries();
  EXPECT_EQ(entries[0].frame_id, "scene1/0/d435");
  EXPECT_NE(entries[0].message.find("depth1.png"), std::string::npos);
  EXPECT_THROW(load_frame(*dataset, 0, OnError::kFail, &log), IoError);
  EXPECT_THROW(parse_on_error("ignore"), std::invalid_argument);
}

TEST_F(TransCgBadInput, NonFiniteDepthIsCountedNotLeaked) {
  // A float EXR where a PNG is expected is still read as metres; NaN/Inf become 0 and count.
  cv::Mat depth(10, 10, CV_32FC1, cv::Scalar(0.5));
  depth.at<float>(3, 3) = std::numeric_limits<float>::quiet_NaN();
  depth.at<float>(4, 4) = -std::numeric_limits<float>::infinity();
  depth.at<float>(5, 5) = -0.25f;
  write_depth_exr(dir / "nan.exr", depth);
  std::size_t bad = 0;
  const cv::Mat read = read_depth(dir / "nan.exr", DepthUnits(1.0), &bad);
  EXPECT_EQ(bad, 2u);
  EXPECT_EQ(cv::countNonZero(read == 0), 3);
  EXPECT_EQ(cv::countNonZero(read != read), 0);
}

class ClearGraspBadInput : public ::testing::Test {
 protected:
  void SetUp() override {
    synth::SynthOptions options;
    options.scenes = 1;
    options.perspectives = 1;
    options.width = 64;
    options.height = 48;
    synth::write_cleargrasp(dir.path(), options);
  }
  std::unique_ptr<Dataset> open(std::vector<std::string> subsets = {}) const {
    return open_dataset({"cleargrasp", dir.path(), {}, {}, std::move(subsets)});
  }
  TempDir dir;
};

TEST_F(ClearGraspBadInput, YamlIntrinsics) {
  const fs::path yaml = dir / "real-val" / "d435" / "camera_intrinsics.yaml";
  std::ofstream(yaml) << "xres: 1280\nyres: 720\nfx: 921\nfy: 921\ncx: 642\n";
  expect_error([&] { open({"real-val"}); }, yaml, "missing key 'cy'");
  std::ofstream(yaml) << "xres: 1280\nyres: 720\nfx: wide\nfy: 921\ncx: 642\ncy: 359\n";
  expect_error([&] { open({"real-val"}); }, yaml, "'fx' is not a number");
  std::ofstream(yaml) << "xres: [1280\nyres: 720\n";
  expect_error([&] { open({"real-val"}); }, yaml, "malformed YAML");
  std::ofstream(yaml) << "- 1\n- 2\n";
  expect_error([&] { open({"real-val"}); }, yaml, "expected a YAML mapping");
  fs::remove(yaml);
  expect_error([&] { open({"real-val/d435"}); }, yaml, "not found");
  EXPECT_EQ(open({"real-test"})->size(), 2u);
}

TEST_F(ClearGraspBadInput, BrokenExrJsonAndMasks) {
  const auto dataset = open();
  const fs::path real = dir / "real-val" / "d435";
  truncate_file(real / "000000000-opaque-depth-img.exr", 0.6);
  expect_error([&] { dataset->load("real-val/d435/000000000"); },
               real / "000000000-opaque-depth-img.exr", "real-val/d435/000000000");
  const fs::path d415 = dir / "real-test" / "d415";
  std::ofstream(d415 / "000000000-transparent-depth-img.exr") << "v/1\x01 not an exr";
  expect_error([&] { dataset->load("real-test/d415/000000000"); },
               d415 / "000000000-transparent-depth-img.exr", "");
  const fs::path syn = dir / "synthetic-val" / "cup-with-waves-val";
  const fs::path json_file = syn / "json-files" / "000000000-masks.json";
  json j = read_json_file(json_file);
  j["camera"].erase("field_of_view");
  write_json_file(json_file, j);
  expect_error([&] { dataset->load("synthetic-val/cup-with-waves-val/000000000"); }, json_file,
               "missing key 'field_of_view'");
  const fs::path mask = dir / "synthetic-test" / "star-bath-bomb-test" / "segmentation-masks" /
                        "000000000-segmentation-mask.png";
  hdc::io::write_png(mask, cv::Mat(48, 64, CV_16UC1, cv::Scalar(1)));
  expect_error([&] { dataset->load("synthetic-test/star-bath-bomb-test/000000000"); }, mask,
               "expected an 8-bit mask");
  const fs::path d435 = dir / "real-test" / "d435";
  hdc::io::write_rgb(d435 / "000000000-transparent-rgb-img.jpg",
                     cv::Mat(40, 64, CV_8UC3, cv::Scalar(1, 2, 3)));
  expect_error([&] { dataset->load("real-test/d435/000000000"); },
               d435 / "000000000-transparent-depth-img.exr", "but the RGB image");
}

TEST_F(ClearGraspBadInput, SubsetSelection) {
  expect_error([&] { open({"real-train"}); }, dir.path(), "unknown ClearGrasp subset");
  expect_error([&] { open({"real-val/d415"}); }, dir / "real-val" / "d415",
               "subset folder not found");
  expect_error([&] { open({"real-val/d435/x"}); }, dir.path(), "unknown ClearGrasp subset");
  fs::remove_all(dir / "synthetic-test" / "star-bath-bomb-test" / "rgb-imgs");
  expect_error([&] { open({"synthetic-test"}); },
               dir / "synthetic-test" / "star-bath-bomb-test" / "rgb-imgs", "folder not found");
  TempDir empty;
  expect_error(
      [&] {
        open_dataset({"cleargrasp", empty.path(), {}, {}, {}});
      },
      empty.path(), "no ClearGrasp subset folders");
  fs::create_directories(empty / "real-val" / "d435");
  std::ofstream(empty / "real-val" / "d435" / "camera_intrinsics.yaml")
      << "xres: 1280\nyres: 720\nfx: 921\nfy: 921\ncx: 642\ncy: 359\n";
  expect_error(
      [&] {
        open_dataset({"cleargrasp", empty.path(), {}, {}, {}});
      },
      empty.path(), "selection holds no frames");
  expect_error(
      [&] {
        open_dataset({"nyu", empty.path(), "test", "both", {}});
      },
      empty.path(), "unknown dataset 'nyu'");
}

}  // namespace
}  // namespace hdc::io
