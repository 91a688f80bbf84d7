// core::DirectoryLock: one holder at a time, released with the object.
#include "core/directory_lock.h"

#include <gtest/gtest.h>

#include <filesystem>

#include "core/file_error.h"
#include "support/test_support.h"

namespace {

TEST(DirectoryLock, OneHolderAtATime) {
  hdc::test::TempDir dir;
  {
    hdc::core::DirectoryLock first(dir.path());
    EXPECT_THROW(hdc::core::DirectoryLock second(dir.path()), hdc::core::FileError);
  }
  EXPECT_NO_THROW(hdc::core::DirectoryLock again(dir.path()));
  EXPECT_THROW(hdc::core::DirectoryLock missing(dir / "missing"), hdc::core::FileError);
  // No lock file is left behind.
  EXPECT_TRUE(std::filesystem::is_empty(dir.path()));
}

}  // namespace
