// The reader registry (io/dataset_registry.h): what each reader declares, and the one check of
// DatasetOptions against it that open_dataset and every caller run.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "io/dataset.h"
#include "io/dataset_registry.h"
#include "io/error.h"
#include "io/synth.h"
#include "support/test_support.h"

namespace hdc::io {
namespace {

using hdc::test::TempDir;

// The IoError message of f(), or "" (a test failure) when it does not throw one.
template <typename F>
std::string io_error(F&& f) {
  try {
    f();
  } catch (const IoError& e) {
    EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos) << e.what();
    return e.what();
  }
  ADD_FAILURE() << "no IoError";
  return {};
}

bool contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

TEST(DatasetRegistry, ListsBothReadersWithTheirOptions) {
  // These two first, in this order (a reader added later is listed after them).
  const std::vector<std::string> names = dataset_names();
  ASSERT_GE(names.size(), 2u);
  EXPECT_EQ(names[0], "transcg");
  EXPECT_EQ(names[1], "cleargrasp");

  const DatasetReaderInfo& transcg = find_dataset_reader("transcg");
  EXPECT_EQ(transcg.display_name, "TransCG");
  EXPECT_EQ(transcg.default_protocol, "transcg");
  EXPECT_FALSE(transcg.description.empty());
  ASSERT_EQ(transcg.options.size(), 2u);
  const ReaderOption* split = find_option(transcg, DatasetOption::kSplit);
  ASSERT_NE(split, nullptr);
  EXPECT_EQ(split->values, (std::vector<std::string>{"train", "test", "all"}));
  EXPECT_EQ(split->default_value, "test");
  const ReaderOption* camera = find_option(transcg, DatasetOption::kCamera);
  ASSERT_NE(camera, nullptr);
  EXPECT_EQ(camera->values, (std::vector<std::string>{"d435", "l515", "both"}));
  EXPECT_EQ(camera->default_value, "both");
  EXPECT_EQ(find_option(transcg, DatasetOption::kSubsets), nullptr);
  EXPECT_TRUE(transcg.frames.rgb && transcg.frames.raw_depth && transcg.frames.gt_depth &&
              transcg.frames.mask && transcg.frames.intrinsics && transcg.frames.objects);
  EXPECT_NE(transcg.gt_normals.path, nullptr);
  EXPECT_NE(transcg.open, nullptr);

  const DatasetReaderInfo& cleargrasp = find_dataset_reader("cleargrasp");
  EXPECT_EQ(cleargrasp.display_name, "ClearGrasp");
  EXPECT_EQ(cleargrasp.default_protocol, "cleargrasp");
  ASSERT_EQ(cleargrasp.options.size(), 1u);
  const ReaderOption* subsets = find_option(cleargrasp, DatasetOption::kSubsets);
  ASSERT_NE(subsets, nullptr);
  EXPECT_EQ(subsets->values,
            (std::vector<std::string>{"real-test", "real-val", "synthetic-val", "synthetic-test"}));
  EXPECT_EQ(subsets->default_value, "");
  EXPECT_EQ(find_option(cleargrasp, DatasetOption::kSplit), nullptr);
  EXPECT_EQ(find_option(cleargrasp, DatasetOption::kCamera), nullptr);
  EXPECT_FALSE(cleargrasp.frames.objects);
  EXPECT_FALSE(cleargrasp.frames.note.empty());  // the synthetic frames' derived input depth
}

TEST(DatasetRegistry, UnknownDatasetListsTheKnownOnes) {
  const std::string message = io_error([] { find_dataset_reader("nyu"); });
  EXPECT_TRUE(contains(message, "unknown dataset 'nyu' (the readers are transcg")) << message;
  for (const std::string& name : dataset_names()) EXPECT_TRUE(contains(message, name)) << message;
  EXPECT_EQ(dataset_reader("nyu"), nullptr);
  TempDir dir;
  const std::string opened = io_error([&] { open_dataset({"nyu", dir.path(), {}, {}, {}}); });
  EXPECT_TRUE(contains(opened, dir.path().string())) << opened;
  EXPECT_TRUE(contains(opened, "unknown dataset 'nyu' (the readers are transcg")) << opened;
}

TEST(DatasetRegistry, AnotherReadersOptionIsRefusedNamingIt) {
  TempDir dir;
  synth::SynthOptions options;
  options.scenes = 1;
  options.perspectives = 1;
  options.width = 64;
  options.height = 36;
  synth::write_transcg(dir / "t", options);
  synth::write_cleargrasp(dir / "c", options);

  // --camera on cleargrasp: refused before any file is read, naming the option, its value, the
  // reader and the options it does take.
  const std::string camera = io_error([&] {
    open_dataset({"cleargrasp", dir / "c", {}, "l515", {}});
  });
  EXPECT_TRUE(contains(camera, (dir / "c").string())) << camera;
  EXPECT_TRUE(contains(camera,
                       "--camera l515: the cleargrasp reader takes no --camera option "
                       "(its options: --subset)"))
      << camera;
  // Its default value given explicitly is still an option the reader does not take.
  EXPECT_TRUE(contains(io_error([&] {
                         open_dataset({"cleargrasp", dir / "c", "test", {}, {}});
                       }),
                       "--split test: the cleargrasp reader takes no --split option"));
  // --subset on transcg.
  const std::string subset = io_error([&] {
    open_dataset({"transcg", dir / "t", {}, {}, {"real-val"}});
  });
  EXPECT_TRUE(contains(subset,
                       "--subset real-val: the transcg reader takes no --subset option "
                       "(its options: --split and --camera)"))
      << subset;
  // The same check spelled for Python callers.
  const std::string python = io_error([&] {
    check_dataset_options({"cleargrasp", dir / "c", {}, "l515", {}}, OptionSpelling::kPython);
  });
  EXPECT_TRUE(contains(python,
                       "camera='l515': the cleargrasp reader takes no camera option "
                       "(its options: subset)"))
      << python;

  // Without them both open.
  EXPECT_GT(open_dataset({"cleargrasp", dir / "c", {}, {}, {}})->size(), 0u);
  EXPECT_GT(open_dataset({"transcg", dir / "t", "all", "d435", {}})->size(), 0u);
}

TEST(DatasetRegistry, ValuesAreCheckedAndDefaultsFilledIn) {
  TempDir dir;
  const std::string split = io_error([&] {
    check_dataset_options({"transcg", dir.path(), "validation", {}, {}});
  });
  EXPECT_TRUE(contains(split,
                       "--split validation: unknown TransCG split 'validation' (the "
                       "splits are train, test and all)"))
      << split;
  for (const char* bad : {"real-train", "real-val/d435/x", "real-val//d435", "/real-val"})
    EXPECT_TRUE(contains(io_error([&] {
                           check_dataset_options({"cleargrasp", dir.path(), {}, {}, {bad}});
                         }),
                         "unknown ClearGrasp subset"))
        << bad;
  EXPECT_NO_THROW(check_dataset_options(
      {"cleargrasp", dir.path(), {}, {}, {"real-val", "real-val/d435/", "synthetic-val/x-val"}}));

  const DatasetOptions transcg = resolve_dataset_options({"transcg", dir.path(), {}, {}, {}});
  EXPECT_EQ(transcg.split, "test");
  EXPECT_EQ(transcg.camera, "both");
  EXPECT_EQ(resolve_dataset_options({"transcg", dir.path(), "all", "l515", {}}).camera, "l515");
  const DatasetOptions cleargrasp =
      resolve_dataset_options({"cleargrasp", dir.path(), {}, {}, {"real-val"}});
  EXPECT_FALSE(cleargrasp.split.has_value());
  EXPECT_FALSE(cleargrasp.camera.has_value());
  EXPECT_EQ(cleargrasp.subsets, std::vector<std::string>{"real-val"});
  // Resolved options pass the check again (callers may resolve twice).
  EXPECT_NO_THROW(check_dataset_options(transcg));
}

}  // namespace
}  // namespace hdc::io
