// core's atomic file writing: complete files only, no temporary left behind, errors naming it.
#include "core/atomic_file.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "core/file_error.h"
#include "support/test_support.h"

namespace {

namespace fs = std::filesystem;

TEST(AtomicFile, WritesCreatesFoldersAndLeavesNoTemporary) {
  hdc::test::TempDir dir;
  const fs::path target = dir / "a/b/table.csv";
  hdc::core::write_file_atomically(target, "x,y\n");
  hdc::core::write_file_atomically(target, "x,y\n1,2\n");
  EXPECT_EQ(hdc::core::read_file(target), "x,y\n1,2\n");
  std::size_t files = 0;
  for (const auto& e : fs::directory_iterator(dir / "a/b")) {
    ++files;
    EXPECT_EQ(e.path().filename(), "table.csv");
  }
  EXPECT_EQ(files, 1u);
}

TEST(AtomicFile, UncommittedTemporaryIsRemovedAndKeepsItsExtension) {
  hdc::test::TempDir dir;
  fs::path temp;
  {
    hdc::core::AtomicFile file(dir / "image.png");
    temp = file.temp_path();
    EXPECT_EQ(temp.extension(), ".png");
    EXPECT_EQ(temp.parent_path(), dir.path());
    std::ofstream(temp) << "partial";
  }
  EXPECT_FALSE(fs::exists(temp));
  EXPECT_FALSE(fs::exists(dir / "image.png"));
}

TEST(AtomicFile, ErrorsNameTheFile) {
  hdc::test::TempDir dir;
  std::ofstream(dir / "plain") << "a file, not a folder";
  try {
    hdc::core::write_file_atomically(dir / "plain/x.json", "{}");
    FAIL() << "wrote below a file";
  } catch (const hdc::core::FileError& e) {
    EXPECT_EQ(e.file(), (dir / "plain/x.json").string());
  }
  EXPECT_THROW(hdc::core::read_file(dir / "missing.json"), hdc::core::FileError);
}

}  // namespace
