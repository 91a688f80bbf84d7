#include "io/npy.h"

#include <gtest/gtest.h>

#include <fstream>
#include <string>

#include "io/error.h"
#include "support/test_support.h"

namespace hdc::io {
namespace {

using hdc::test::TempDir;

void write_bytes(const std::filesystem::path& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary) << bytes;
}

std::string read_bytes(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// Expects read_npy(path) to throw an IoError whose message names the file and contains `what`.
void expect_npy_error(const std::filesystem::path& path, const std::string& what) {
  try {
    read_npy(path);
    FAIL() << "no error for " << path;
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find(path.string()), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
  }
}

TEST(Npy, Float32RoundTrip) {
  TempDir dir;
  const std::vector<float> values = {1.5f, -2.0f, 3.25f, 0.0f, 1e-7f, 6.0f};
  write_npy(dir / "a.npy", {2, 3}, values.data());
  const NpyArray array = read_npy(dir / "a.npy");
  EXPECT_EQ(array.dtype, "<f4");
  EXPECT_EQ(array.shape, (std::vector<std::int64_t>{2, 3}));
  EXPECT_EQ(array.data, values);
  // Header padded so the data start at a multiple of 64 bytes, as numpy does.
  EXPECT_EQ((read_bytes(dir / "a.npy").size() - values.size() * 4) % 64, 0u);
}

TEST(Npy, Float64KeepsPrecision) {
  TempDir dir;
  const double k[9] = {927.17, 0, 651.32, 0, 927.37, 349.62, 0, 0, 1};
  write_npy_f64(dir / "k.npy", {3, 3}, k);
  std::vector<std::int64_t> shape;
  const std::vector<double> values = read_npy_f64(dir / "k.npy", &shape);
  EXPECT_EQ(shape, (std::vector<std::int64_t>{3, 3}));
  for (int i = 0; i < 9; ++i) EXPECT_EQ(values[i], k[i]);
  const NpyArray as_float = read_npy(dir / "k.npy");
  EXPECT_EQ(as_float.dtype, "<f8");
  EXPECT_FLOAT_EQ(as_float.data[0], 927.17f);
}

TEST(Npy, ReadsWhatNumpyWrites) {
  const std::string python = hdc::test::python3();
  TempDir dir;
  const auto path = dir / "np.npy";
  const std::string cmd = python + " -c \"import numpy as np; np.save('" + path.string() +
                          "', np.arange(24, dtype='<f8').reshape(2,3,4) / 8)\"";
  if (hdc::test::run_command(cmd) != 0) GTEST_SKIP() << "numpy not available to " << python;
  const NpyArray array = read_npy(path);
  EXPECT_EQ(array.shape, (std::vector<std::int64_t>{2, 3, 4}));
  ASSERT_EQ(array.data.size(), 24u);
  for (int i = 0; i < 24; ++i) EXPECT_FLOAT_EQ(array.data[i], i / 8.0f);
}

TEST(Npy, NumpyReadsWhatWeWrite) {
  TempDir dir;
  const std::vector<float> values = {1, 2, 3, 4, 5, 6};
  write_npy(dir / "w.npy", {3, 2}, values.data());
  std::string out;
  const std::string cmd = hdc::test::python3() + " -c \"import numpy as np; a=np.load('" +
                          (dir / "w.npy").string() + "'); print(a.dtype, a.shape, a.sum())\"";
  if (hdc::test::run_command(cmd, &out) != 0) GTEST_SKIP() << "numpy not available: " << out;
  EXPECT_EQ(out, "float32 (3, 2) 21.0\n");
}

TEST(Npy, RejectsBadInput) {
  TempDir dir;
  const std::vector<float> values(9, 1.0f);
  write_npy(dir / "good.npy", {3, 3}, values.data());
  const std::string good = read_bytes(dir / "good.npy");

  expect_npy_error(dir / "missing.npy", "not found");

  write_bytes(dir / "magic.npy", "PK\x03\x04 this is a zip");
  expect_npy_error(dir / "magic.npy", "bad magic");

  write_bytes(dir / "trunc.npy", good.substr(0, good.size() - 5));
  expect_npy_error(dir / "trunc.npy", "truncated");

  write_bytes(dir / "trunc-header.npy", good.substr(0, 30));
  expect_npy_error(dir / "trunc-header.npy", "truncated");

  write_bytes(dir / "trailing.npy", good + "xx");
  expect_npy_error(dir / "trailing.npy", "trailing");

  auto with_header = [&](const std::string& name, const std::string& from, const std::string& to) {
    std::string bytes = good;
    const auto at = bytes.find(from);
    ASSERT_NE(at, std::string::npos);
    bytes.replace(at, from.size(), to);
    write_bytes(dir / name, bytes);
  };
  with_header("big.npy", "<f4", ">f4");
  expect_npy_error(dir / "big.npy", "unsupported .npy dtype '>f4'");
  with_header("int.npy", "<f4", "<i4");
  expect_npy_error(dir / "int.npy", "unsupported .npy dtype '<i4'");
  with_header("fortran.npy", "False", "True ");
  expect_npy_error(dir / "fortran.npy", "Fortran");
  with_header("garbled.npy", "'shape'", "'shap' ");
  expect_npy_error(dir / "garbled.npy", "malformed");
  with_header("version.npy", std::string("\x93NUMPY\x01", 7), std::string("\x93NUMPY\x07", 7));
  expect_npy_error(dir / "version.npy", "version");
}

}  // namespace
}  // namespace hdc::io
