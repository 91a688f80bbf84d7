// The HDF5 prediction store under hostile conditions and the one
// process-wide HDF5 lock.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <atomic>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <thread>

#include "core/hdf5_handle.h"
#include "io/error.h"
#include "io/prediction_store.h"
#include "io/stale_temp_files.h"
#include "support/error_of.h"
#include "support/test_support.h"

namespace hdc::io {
namespace {

namespace fs = std::filesystem;
using core::Hdf5Handle;
using core::Hdf5Lock;
using hdc::test::TempDir;

bool contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

cv::Mat noise(int rows, int cols, int seed) {
  cv::Mat m(rows, cols, CV_32FC1);
  cv::RNG rng(static_cast<std::uint64_t>(seed));
  rng.fill(m, cv::RNG::UNIFORM, 0.1, 5.0);
  return m;
}

// Point 1: a full disk under OUTDIR. The write runs in a child process (this test program run
// again, FullDiskChild) whose file size limit (`ulimit -f`, with SIGXFSZ ignored: the same
// EFBIG/ENOSPC path as a full disk) is small. It must get an IoError naming the target and then
// exit normally, through HDF5's atexit shutdown, which crashed with SIGSEGV after a failed
// H5Fclose. No file may be left behind. (A fork() would not do: the child's exit hangs in
// libraries whose threads were not forked.)
TEST(Hdf5Store, FullDiskIsAClearErrorAndACleanExit) {
  TempDir dir;
  const fs::path target = dir / "predictions.h5";
  const fs::path report = dir / "message.txt";
  std::string log;
  const int status = hdc::test::run_command(
      "ulimit -f 400 && trap '' XFSZ && HDC_FULL_DISK_TARGET='" + target.string() +
          "' HDC_FULL_DISK_REPORT='" + report.string() + "' exec /proc/" +
          std::to_string(::getpid()) + "/exe --gtest_filter=Hdf5Store.FullDiskChild",
      &log);
  EXPECT_EQ(status, 0) << "the child did not exit cleanly (139 = SIGSEGV):\n" << log;
  std::ifstream in(report);
  const std::string message((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_TRUE(contains(message, target.string())) << message;
  EXPECT_TRUE(contains(message, "File too large")) << message;  // the OS's reason
  EXPECT_FALSE(fs::exists(target));
  for (const auto& e : fs::directory_iterator(dir.path()))
    EXPECT_EQ(e.path(), report) << "left behind: " << e.path();
}

// The child of FullDiskIsAClearErrorAndACleanExit (skipped when run on its own).
TEST(Hdf5Store, FullDiskChild) {
  const char* target = std::getenv("HDC_FULL_DISK_TARGET");
  const char* report = std::getenv("HDC_FULL_DISK_REPORT");
  if (target == nullptr || report == nullptr)
    GTEST_SKIP() << "run by FullDiskIsAClearErrorAndACleanExit";
  try {
    PredictionStoreWriter writer(target);
    for (int i = 0; i < 8; ++i) writer.write("scene1/" + std::to_string(i), noise(200, 200, i));
    writer.finish();
    ADD_FAILURE() << "no IoError although the file size limit was reached";
  } catch (const IoError& e) {
    std::ofstream(report) << e.what();
  }
}

// Point 5: a run killed during its final write leaves `.predictions.tmp-<pid>-<n>.h5`; the next
// writer of that target removes it, but not a live process's file nor another target's.
TEST(Hdf5Store, StaleTemporaryStoresAreRemoved) {
  TempDir dir;
  const pid_t gone = ::fork();
  if (gone == 0) std::_Exit(0);
  ASSERT_GT(gone, 0);
  ::waitpid(gone, nullptr, 0);
  const std::string dead = std::to_string(gone);
  const std::string alive = std::to_string(::getpid());
  const fs::path stale = dir / (".predictions.tmp-" + dead + "-0.h5");
  const fs::path live = dir / (".predictions.tmp-" + alive + "-99.h5");
  const fs::path other = dir / (".other.tmp-" + dead + "-0.h5");
  const fs::path lookalike = dir / (".predictions.tmp-x" + dead + "-0.h5");
  for (const fs::path& p : {stale, live, other, lookalike}) std::ofstream(p) << "partial";
  {
    PredictionStoreWriter writer(dir / "predictions.h5");
    writer.write("a/1", noise(4, 4, 1));
    writer.finish();
  }
  EXPECT_FALSE(fs::exists(stale));
  EXPECT_TRUE(fs::exists(live));
  EXPECT_TRUE(fs::exists(other));
  EXPECT_TRUE(fs::exists(lookalike));
  EXPECT_TRUE(fs::exists(dir / "predictions.h5"));
  EXPECT_TRUE(remove_stale_temp_files(dir / "other.h5") == std::vector<fs::path>{other});
}

// Writes `file` with one float dataset `name` of `dims` (chunked, nothing written: a hostile
// store can declare any size at no cost) and optionally the hdc_methods attribute as h5py writes
// a Python str by default (variable-length UTF-8).
void write_raw_store(const fs::path& file, const std::string& name,
                     const std::vector<hsize_t>& dims, const std::string& vlen_methods = {}) {
  Hdf5Lock lock;
  Hdf5Handle f(H5Fcreate(file.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT), H5Fclose);
  ASSERT_TRUE(f.ok());
  Hdf5Handle space(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr), H5Sclose);
  Hdf5Handle lcpl(H5Pcreate(H5P_LINK_CREATE), H5Pclose);
  H5Pset_create_intermediate_group(lcpl.get(), 1);
  Hdf5Handle dcpl(H5Pcreate(H5P_DATASET_CREATE), H5Pclose);
  std::vector<hsize_t> chunk(dims.size(), 1);
  H5Pset_chunk(dcpl.get(), static_cast<int>(chunk.size()), chunk.data());
  Hdf5Handle d(H5Dcreate2(f.get(), name.c_str(), H5T_IEEE_F32LE, space.get(), lcpl.get(),
                          dcpl.get(), H5P_DEFAULT),
               H5Dclose);
  ASSERT_TRUE(d.ok());
  if (!vlen_methods.empty()) {
    Hdf5Handle type(H5Tcopy(H5T_C_S1), H5Tclose);
    H5Tset_size(type.get(), H5T_VARIABLE);
    H5Tset_cset(type.get(), H5T_CSET_UTF8);
    Hdf5Handle scalar(H5Screate(H5S_SCALAR), H5Sclose);
    Hdf5Handle attr(
        H5Acreate2(f.get(), "hdc_methods", type.get(), scalar.get(), H5P_DEFAULT, H5P_DEFAULT),
        H5Aclose);
    const char* text = vlen_methods.c_str();
    ASSERT_GE(H5Awrite(attr.get(), type.get(), &text), 0);
  }
}

// Point 14: a dataset declaring a huge size is refused with its name and size, before anything
// is allocated (was: OpenCV's raw allocation failure, no file named).
TEST(Hdf5Store, HugeDeclaredDatasetIsAClearError) {
  TempDir dir;
  const fs::path file = dir / "huge.h5";
  write_raw_store(file, "/scene1/0/d435", {100000, 100000});
  auto source = PredictionSource::open(file);
  const std::string m = test::error_of<IoError>([&] { source->read("scene1/0/d435"); });
  EXPECT_TRUE(contains(m, file.string())) << m;
  EXPECT_TRUE(contains(m, "/scene1/0/d435")) << m;
  EXPECT_TRUE(contains(m, "100000x100000")) << m;
  write_raw_store(dir / "huge2.h5", "/scene1/0/d435",
                  {1ULL << 62, 1ULL << 62, 4});  // overflows 64 bits
  const std::string m2 = test::error_of<IoError>(
      [&] { PredictionSource::open(dir / "huge2.h5")->read("scene1/0/d435"); });
  EXPECT_TRUE(contains(m2, "declares")) << m2;
}

// Point 17: hdc_methods as h5py writes it by default (variable-length string) is accepted, and a
// message about a dataset of a multi-method store names its path once (was /m/m/...).
TEST(Hdf5Store, VariableLengthMethodsAttributeAndSinglePrefix) {
  TempDir dir;
  const fs::path file = dir / "multi.h5";
  write_raw_store(file, "/mine/scene1/0/d435", {1, 2, 3, 4}, R"(["mine", "theirs"])");
  auto source = PredictionSource::open(file, "mine");
  EXPECT_TRUE(source->contains("scene1/0/d435"));
  const std::string m = test::error_of<IoError>([&] { source->read("scene1/0/d435"); });
  EXPECT_TRUE(contains(m, file.string() + ":/mine/scene1/0/d435")) << m;
  EXPECT_FALSE(contains(m, "/mine/mine")) << m;
  const std::string which = test::error_of<IoError>([&] { PredictionSource::open(file); });
  EXPECT_TRUE(contains(which, "mine, theirs")) << which;
}

// One lock for every HDF5 user of the process. While this thread holds it, a store
// cannot be opened by another thread (it was a private lock of prediction_store.cpp).
TEST(Hdf5Store, StoreUsesTheProcessWideLock) {
  TempDir dir;
  {
    PredictionStoreWriter writer(dir / "p.h5");
    writer.write("a/1", noise(4, 4, 1));
    writer.finish();
  }
  std::atomic<bool> opened{false};
  std::thread other;
  {
    Hdf5Lock lock;
    other = std::thread([&] {
      auto source = PredictionSource::open(dir / "p.h5");
      opened = true;
    });
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    EXPECT_FALSE(opened.load()) << "the store was opened while the HDF5 lock was held";
  }
  other.join();
  EXPECT_TRUE(opened.load());
}

// Predictions are compressed by us (libdeflate) and written as raw chunks. The file
// must still declare HDF5's standard shuffle and deflate filters, so that any reader (h5py,
// h5dump) decodes it, and the values must come back bit for bit.
TEST(Hdf5Store, ChunksWrittenDirectlyDeclareTheStandardFiltersAndReadBackExactly) {
  TempDir dir;
  const cv::Mat values = noise(37, 53, 7);
  {
    PredictionStoreWriter writer(dir / "p.h5");
    writer.write("scene1/0/d435", values);
    writer.finish();
  }
  {
    Hdf5Lock lock;
    Hdf5Handle file(H5Fopen((dir / "p.h5").c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
    ASSERT_TRUE(file.ok());
    Hdf5Handle dset(H5Dopen2(file.get(), "/scene1/0/d435", H5P_DEFAULT), H5Dclose);
    ASSERT_TRUE(dset.ok());
    Hdf5Handle dcpl(H5Dget_create_plist(dset.get()), H5Pclose);
    ASSERT_EQ(H5Pget_nfilters(dcpl.get()), 2);
    unsigned flags = 0;
    std::size_t n = 1;
    unsigned level = 0;
    EXPECT_EQ(H5Pget_filter2(dcpl.get(), 0, &flags, &n, &level, 0, nullptr, nullptr),
              H5Z_FILTER_SHUFFLE);
    n = 1;
    EXPECT_EQ(H5Pget_filter2(dcpl.get(), 1, &flags, &n, &level, 0, nullptr, nullptr),
              H5Z_FILTER_DEFLATE);
    // Stored smaller than raw (the chunk really is compressed), read through HDF5's filters.
    EXPECT_LT(H5Dget_storage_size(dset.get()), values.total() * sizeof(float));
    cv::Mat back(values.size(), CV_32FC1);
    ASSERT_GE(H5Dread(dset.get(), H5T_NATIVE_FLOAT, H5S_ALL, H5S_ALL, H5P_DEFAULT, back.data), 0);
    EXPECT_EQ(std::memcmp(back.data, values.data, values.total() * sizeof(float)), 0);
  }
  EXPECT_EQ(
      cv::norm(PredictionSource::open(dir / "p.h5")->read("scene1/0/d435"), values, cv::NORM_INF),
      0.0);
}

}  // namespace
}  // namespace hdc::io
