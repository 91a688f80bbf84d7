// Hostile inputs at the io boundary: each must be a clear IoError naming the file at
// fault (or be handled correctly), never a crash, a silent grey/stretched/duplicated result or a
// library's raw exception.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>

#include "io/dataset.h"
#include "io/error.h"
#include "io/image.h"
#include "io/npy.h"
#include "io/path_checks.h"
#include "io/synth.h"
#include "support/error_of.h"
#include "support/json_files.h"
#include "support/test_support.h"

namespace hdc::io {
namespace {

namespace fs = std::filesystem;
using hdc::test::TempDir;
using nlohmann::json;

bool contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

using test::read_json_file;
using test::write_json_file;

// Point 7: libjpeg fills a truncated JPEG with grey and reports success; we must not.
TEST(HostileInput, TruncatedJpegIsAnError) {
  TempDir dir;
  cv::Mat rgb(96, 128, CV_8UC3);
  cv::randu(rgb, 0, 255);
  write_rgb(dir / "good.jpg", rgb);
  EXPECT_EQ(read_rgb(dir / "good.jpg").size(), rgb.size());
  std::ifstream in(dir / "good.jpg", std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  for (const double keep : {0.5, 0.9}) {
    std::ofstream(dir / "cut.jpg", std::ios::binary | std::ios::trunc)
        << bytes.substr(0, static_cast<std::size_t>(bytes.size() * keep));
    const std::string message = test::error_of<IoError>([&] { read_rgb(dir / "cut.jpg"); });
    EXPECT_TRUE(contains(message, (dir / "cut.jpg").string())) << message;
    EXPECT_TRUE(contains(message, "corrupt or truncated")) << message;
  }
}

// What f() writes to stderr (fd 2, where libpng's default handler prints).
template <typename F>
std::string stderr_of(F&& f) {
  TempDir dir;
  std::fflush(stderr);
  const int saved = ::dup(2);
  const int file = ::open((dir / "stderr.txt").c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0600);
  ::dup2(file, 2);
  try {
    f();
  } catch (...) {
  }
  std::fflush(stderr);
  ::dup2(saved, 2);
  ::close(saved);
  ::close(file);
  std::ifstream in(dir / "stderr.txt");
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// Point 17: a damaged PNG is our one-line error, with no "libpng error:" printed ahead of it.
TEST(HostileInput, DamagedPngPrintsNothingButOurError) {
  TempDir dir;
  cv::Mat rgb(48, 64, CV_8UC3);
  cv::randu(rgb, 0, 255);
  write_rgb(dir / "good.png", rgb);
  EXPECT_EQ(cv::norm(read_rgb(dir / "good.png"), rgb, cv::NORM_INF), 0.0);
  cv::Mat depth(48, 64, CV_32FC1);
  cv::randu(depth, 0.2, 2.0);
  write_depth_png16(dir / "depth.png", depth, 1000);
  std::ifstream in(dir / "good.png", std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::ofstream(dir / "cut.png", std::ios::binary) << bytes.substr(0, bytes.size() / 2);
  for (const auto& read : std::vector<std::function<void()>>{
           [&] { read_rgb(dir / "cut.png"); }, [&] { read_mask(dir / "cut.png"); },
           [&] { read_depth(dir / "cut.png", kMillimetres); }}) {
    const std::string printed = stderr_of(read);
    EXPECT_EQ(printed, "");
    const std::string m = test::error_of<IoError>(read);
    EXPECT_TRUE(contains(m, (dir / "cut.png").string())) << m;
  }
  // A colour PNG where depth is expected still says what it is.
  const std::string m =
      test::error_of<IoError>([&] { read_depth(dir / "good.png", kMillimetres); });
  EXPECT_TRUE(contains(m, "8-bit image where 16-bit depth is expected (3-channel uint8)")) << m;
}

// Point 17: a directory or FIFO where a file is expected is said to be one, not "not found"
// (and a FIFO must not block the reader).
TEST(HostileInput, NotARegularFile) {
  TempDir dir;
  fs::create_directories(dir / "depth.png");
  ASSERT_EQ(::mkfifo((dir / "mask.png").c_str(), 0600), 0);
  ASSERT_EQ(::mkfifo((dir / "k.npy").c_str(), 0600), 0);
  std::string m = test::error_of<IoError>([&] { read_depth(dir / "depth.png", kMillimetres); });
  EXPECT_TRUE(contains(m, "not a regular file (a directory)")) << m;
  m = test::error_of<IoError>([&] { read_mask(dir / "mask.png"); });
  EXPECT_TRUE(contains(m, "not a regular file (a FIFO)")) << m;
  m = test::error_of<IoError>([&] { read_rgb(dir / "mask.png"); });
  EXPECT_TRUE(contains(m, "not a regular file (a FIFO)")) << m;
  m = test::error_of<IoError>([&] { read_npy(dir / "k.npy"); });
  EXPECT_TRUE(contains(m, "not a regular file (a FIFO)")) << m;
  m = test::error_of<IoError>([&] { read_rgb("/dev/null"); });
  EXPECT_TRUE(contains(m, "not a regular file (a character device)")) << m;
  m = test::error_of<IoError>([&] { read_rgb(dir / "absent.png"); });
  EXPECT_TRUE(contains(m, "file not found")) << m;
}

class TransCgHostile : public ::testing::Test {
 protected:
  void SetUp() override {
    synth::SynthOptions options;
    options.scenes = 3;
    options.perspectives = 2;
    options.width = 64;
    options.height = 36;
    synth::write_transcg(dir.path(), options);
  }
  std::unique_ptr<Dataset> open(const std::string& split = "all") const {
    return open_dataset({"transcg", dir.path(), split, "both", {}});
  }
  TempDir dir;
};

// Point 12: a scene listed twice in a split would be scored twice.
TEST_F(TransCgHostile, DuplicateSceneInSplitIsAnError) {
  const fs::path meta = dir / "metadata.json";
  json j = read_json_file(meta);
  const std::size_t before = open("test")->size();
  EXPECT_GT(before, 0u);
  j["test"].push_back(j["test"][0]);
  write_json_file(meta, j);
  const std::string m = test::error_of<IoError>([&] { open("test"); });
  EXPECT_TRUE(contains(m, meta.string())) << m;
  EXPECT_TRUE(contains(m, "twice")) << m;
  EXPECT_TRUE(contains(m, "[test]")) << m;
}

// Point 12: a perspective listed twice (also as 1 and "1", which name the same folder).
TEST_F(TransCgHostile, DuplicatePerspectiveIsAnError) {
  const fs::path scene_meta = dir / "scene1" / "metadata.json";
  json m = read_json_file(scene_meta);
  m["D435_valid_perspective_list"] = json::array({0, 1, "1"});
  write_json_file(scene_meta, m);
  const std::string message = test::error_of<IoError>([&] { open(); });
  EXPECT_TRUE(contains(message, scene_meta.string())) << message;
  EXPECT_TRUE(contains(message, "perspective 1 twice")) << message;
}

// Point 14: a dataset root with a byte that is not UTF-8 (legal on Linux) is refused at open,
// before any frame is scored, with the byte shown.
TEST_F(TransCgHostile, NonUtf8RootIsAClearError) {
  const fs::path odd = dir.path().string() + "-\xff";
  fs::rename(dir.path(), odd);
  const std::string m = test::error_of<IoError>([&] {
    open_dataset({"transcg", odd, "all", "both", {}});
  });
  fs::rename(odd, dir.path());
  EXPECT_TRUE(contains(m, "-\\xFF")) << m;
  EXPECT_TRUE(contains(m, "not valid UTF-8")) << m;
  EXPECT_TRUE(is_utf8(m));
}

// Point 8 (TransCG side): an RGB file missing is an error even when RGB is not decoded.
TEST_F(TransCgHostile, MissingRgbIsAnErrorWithoutDecodingIt) {
  auto dataset = open();
  const fs::path rgb = dataset->record(0).sources.rgb;
  fs::remove(rgb);
  const std::string m =
      test::error_of<IoError>([&] { dataset->load(std::size_t{0}, LoadParts{false}); });
  EXPECT_TRUE(contains(m, rgb.string())) << m;
  EXPECT_TRUE(contains(m, "file not found")) << m;
  EXPECT_NO_THROW(dataset->load(std::size_t{1}, LoadParts{false}));
}

class ClearGraspHostile : public ::testing::Test {
 protected:
  void SetUp() override {
    synth::SynthOptions options;
    options.scenes = 2;
    options.perspectives = 2;
    options.width = 64;
    options.height = 36;
    synth::write_cleargrasp(dir.path(), options);
  }
  std::unique_ptr<Dataset> open() const {
    return open_dataset({"cleargrasp", dir.path(), {}, {}, {}});
  }
  TempDir dir;
};

// Point 8: a frame whose RGB file is missing stays in the list and fails at load, like one whose
// depth or mask is missing (and is a counted skip under --on-error skip, like those).
TEST_F(ClearGraspHostile, MissingRgbKeepsTheFrameAndFailsAtLoad) {
  auto before = open();
  const std::size_t n = before->size();
  ASSERT_GT(n, 2u);
  for (const std::size_t index : {std::size_t{0}, n - 1}) {  // a real and a synthetic frame
    const FrameRecord record = before->record(index);
    fs::remove(record.sources.rgb);
    auto after = open();
    EXPECT_EQ(after->size(), n) << record.id << " vanished from the frame list";
    const auto i = after->find(record.id);
    ASSERT_TRUE(i.has_value()) << record.id;
    const std::string m = test::error_of<IoError>([&] { after->load(*i); });
    EXPECT_TRUE(contains(m, record.sources.rgb)) << m;
    EXPECT_TRUE(contains(m, record.id)) << m;
  }
}

// Point 12: a key given twice in camera_intrinsics.yaml (yaml-cpp would silently pick one).
TEST_F(ClearGraspHostile, DuplicateYamlKeyIsAnError) {
  fs::path yaml;
  for (const auto& e : fs::recursive_directory_iterator(dir.path()))
    if (e.path().filename() == "camera_intrinsics.yaml") yaml = e.path();
  ASSERT_FALSE(yaml.empty());
  std::ofstream(yaml, std::ios::app) << "\nfx: 1.5\n";
  const std::string m = test::error_of<IoError>([&] { open(); });
  EXPECT_TRUE(contains(m, yaml.string())) << m;
  EXPECT_TRUE(contains(m, "key 'fx' appears twice")) << m;
}

}  // namespace
}  // namespace hdc::io
