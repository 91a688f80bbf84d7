// Loading errors: each broken weights file gives one ModelError line naming the file and the
// tensor or field. The broken files are copies of a committed golden edited with the HDF5 C API.
#include <gtest/gtest.h>
#include <hdf5.h>

#include <cmath>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>

#include "model/model.h"
#include "model/weights_file.h"
#include "model_test_support.h"
#include "support/test_support.h"

namespace hdc::model {
namespace {

using model_tests::golden;

const char* kTdc = "hdcnet-smfm0-btmfm0-240x320.h5";   // arch tdcnet, reduced widths
const char* kFull = "hdcnet-smfm1-btmfm1-240x320.h5";  // arch hdcnet, both modules

// A copy of a golden file opened read-write; closed (and flushed) by close() or the destructor.
class EditableCopy {
 public:
  EditableCopy(const hdc::test::TempDir& dir, const char* source) : path_(dir / "edited.h5") {
    std::filesystem::copy_file(golden(source), path_);
    file_ = H5Fopen(path_.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    EXPECT_GE(file_, 0);
  }
  ~EditableCopy() { close(); }
  void close() {
    if (file_ >= 0) H5Fclose(file_);
    file_ = -1;
  }
  hid_t file() const { return file_; }
  const std::filesystem::path& path() const { return path_; }

  void remove(const std::string& link) {
    ASSERT_GE(H5Ldelete(file_, link.c_str(), H5P_DEFAULT), 0);
  }
  void add_float(const std::string& link, const std::vector<hsize_t>& dims) {
    hid_t space = H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr);
    hid_t set = H5Dcreate2(file_, link.c_str(), H5T_IEEE_F32LE, space, H5P_DEFAULT, H5P_DEFAULT,
                           H5P_DEFAULT);
    ASSERT_GE(set, 0);
    std::size_t n = 1;
    for (hsize_t d : dims) n *= d;
    std::vector<float> zeros(n, 0.0f);
    H5Dwrite(set, H5T_NATIVE_FLOAT, H5S_ALL, H5S_ALL, H5P_DEFAULT, zeros.data());
    H5Dclose(set);
    H5Sclose(space);
  }
  void add_int(const std::string& link, hsize_t n) {
    hid_t space = H5Screate_simple(1, &n, nullptr);
    hid_t set = H5Dcreate2(file_, link.c_str(), H5T_STD_I64LE, space, H5P_DEFAULT, H5P_DEFAULT,
                           H5P_DEFAULT);
    ASSERT_GE(set, 0);
    std::vector<long long> values(n, 1);
    H5Dwrite(set, H5T_NATIVE_LLONG, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data());
    H5Dclose(set);
    H5Sclose(space);
  }
  // Sets the first `count` values of a float dataset to NaN / +Inf (alternately).
  void poison(const std::string& link, std::size_t count) {
    hid_t set = H5Dopen2(file_, link.c_str(), H5P_DEFAULT);
    ASSERT_GE(set, 0);
    hid_t space = H5Dget_space(set);
    std::vector<float> values(static_cast<std::size_t>(H5Sget_simple_extent_npoints(space)));
    ASSERT_GE(values.size(), count);
    H5Dread(set, H5T_NATIVE_FLOAT, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data());
    for (std::size_t i = 0; i < count; ++i)
      values[i] = i % 2 ? std::numeric_limits<float>::infinity() : std::nanf("");
    ASSERT_GE(H5Dwrite(set, H5T_NATIVE_FLOAT, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data()), 0);
    H5Sclose(space);
    H5Dclose(set);
  }
  std::string string_attribute(const char* name) {
    hid_t attr = H5Aopen(file_, name, H5P_DEFAULT);
    hid_t type = H5Aget_type(attr);
    std::string value;
    if (H5Tis_variable_str(type) > 0) {
      char* buffer = nullptr;
      H5Aread(attr, type, &buffer);
      value = buffer;
      H5free_memory(buffer);
    } else {
      std::vector<char> buffer(H5Tget_size(type) + 1, '\0');
      H5Aread(attr, type, buffer.data());
      value = buffer.data();
    }
    H5Tclose(type);
    H5Aclose(attr);
    return value;
  }
  void set_string_attribute(const char* name, const std::string& value) {
    if (H5Aexists(file_, name) > 0) H5Adelete(file_, name);
    hid_t type = H5Tcopy(H5T_C_S1);
    H5Tset_size(type, H5T_VARIABLE);
    hid_t space = H5Screate(H5S_SCALAR);
    hid_t attr = H5Acreate2(file_, name, type, space, H5P_DEFAULT, H5P_DEFAULT);
    const char* data = value.c_str();
    H5Awrite(attr, type, &data);
    H5Aclose(attr);
    H5Sclose(space);
    H5Tclose(type);
  }
  void edit_config(const std::function<void(nlohmann::json&)>& edit) {
    nlohmann::json config = nlohmann::json::parse(string_attribute("config_json"));
    edit(config);
    set_string_attribute("config_json", config.dump());
  }

 private:
  std::filesystem::path path_;
  hid_t file_ = -1;
};

// Loads `path`, expecting a ModelError; returns its message after checking it is one line that
// names the file.
std::string load_error(const std::filesystem::path& path) {
  try {
    Model::load(path);
  } catch (const ModelError& e) {
    const std::string msg = e.what();
    EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
    EXPECT_NE(msg.find(path.string()), std::string::npos) << msg;
    return msg;
  }
  ADD_FAILURE() << "no ModelError for " << path;
  return {};
}

#define EXPECT_CONTAINS(text, part) EXPECT_NE((text).find(part), std::string::npos) << (text)

TEST(WeightsFile, GoldenLoadsAndReportsArchAndConfig) {
  Model tdc = Model::load(golden(kTdc));
  EXPECT_EQ(tdc.arch(), "tdcnet");
  EXPECT_EQ(tdc.config().at("embed_dim"), 8);
  Model full = Model::load(golden(kFull));
  EXPECT_EQ(full.arch(), "hdcnet");
  EXPECT_TRUE(full.config().at("smfm").get<bool>());
  EXPECT_TRUE(full.config().at("btmfm").get<bool>());
}

TEST(WeightsFile, MissingFile) {
  hdc::test::TempDir dir;
  EXPECT_CONTAINS(load_error(dir / "nope.h5"), "does not exist");
}

TEST(WeightsFile, TruncatedFile) {
  hdc::test::TempDir dir;
  const std::filesystem::path src = golden(kTdc), dst = dir / "truncated.h5";
  std::ifstream in(src, std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::ofstream(dst, std::ios::binary)
      .write(bytes.data(), static_cast<std::streamsize>(bytes.size() / 2));
  const std::string msg = load_error(dst);
  EXPECT_TRUE(msg.find("truncated") != std::string::npos ||
              msg.find("corrupt") != std::string::npos)
      << msg;
}

TEST(WeightsFile, NotHdf5) {
  hdc::test::TempDir dir;
  std::ofstream(dir / "text.h5") << "this is not an HDF5 file\n";
  EXPECT_CONTAINS(load_error(dir / "text.h5"), "not a readable HDF5 file");
}

TEST(WeightsFile, MissingTensorIsNamed) {
  hdc::test::TempDir dir;
  EditableCopy f(dir, kTdc);
  f.remove("/tensors/decoder.up1._net.0.weight");
  f.close();
  const std::string msg = load_error(f.path());
  EXPECT_CONTAINS(msg, "missing tensor 'decoder.up1._net.0.weight'");
  EXPECT_CONTAINS(msg, "1 problem");
}

TEST(WeightsFile, WrongShapeIsNamed) {
  hdc::test::TempDir dir;
  EditableCopy f(dir, kFull);
  f.remove("/tensors/btmfm.mamba.A_log");
  f.add_float("/tensors/btmfm.mamba.A_log", {3, 5});
  f.close();
  EXPECT_CONTAINS(load_error(f.path()),
                  "tensor 'btmfm.mamba.A_log' has shape (3, 5), expected (128, 16)");
}

TEST(WeightsFile, ExtraTensorIsNamed) {
  hdc::test::TempDir dir;
  EditableCopy f(dir, kTdc);
  f.add_float("/tensors/decoder.up9.weight", {2});
  f.close();
  EXPECT_CONTAINS(load_error(f.path()), "unexpected tensor 'decoder.up9.weight'");
}

TEST(WeightsFile, ModuleTensorsWithTheModuleSwitchedOffAreExtra) {
  // smfm tensors present but the config says smfm false: every one is reported as unexpected.
  hdc::test::TempDir dir;
  EditableCopy f(dir, kFull);
  f.edit_config([](nlohmann::json& c) { c["smfm"] = false; });
  f.close();
  const std::string msg = load_error(f.path());
  EXPECT_CONTAINS(msg, "unexpected tensor 'smfm.0.");
}

// One NaN in a tensor made the network's output a constant that was then
// scored. Every non-finite tensor is named with its count, in the one line of all problems.
TEST(WeightsFile, NonFiniteTensorsAreReportedWithTheOtherProblems) {
  hdc::test::TempDir dir;
  EditableCopy f(dir, kTdc);
  f.poison("/tensors/final.3.bias", 1);
  f.poison("/tensors/decoder.up1._net.0.weight", 3);
  f.remove("/tensors/final.0.weight");
  f.close();
  const std::string msg = load_error(f.path());
  EXPECT_CONTAINS(msg, "tensor 'final.3.bias' holds 1 non-finite value (NaN or Inf)");
  EXPECT_CONTAINS(msg, "tensor 'decoder.up1._net.0.weight' holds 3 non-finite values");
  EXPECT_CONTAINS(msg, "missing tensor 'final.0.weight'");
  EXPECT_CONTAINS(msg, "3 problems");
}

TEST(WeightsFile, NonFloatTensor) {
  hdc::test::TempDir dir;
  EditableCopy f(dir, kTdc);
  f.remove("/tensors/final.3.bias");
  f.add_int("/tensors/final.3.bias", 1);
  f.close();
  EXPECT_CONTAINS(load_error(f.path()), "'/tensors/final.3.bias' is not floating point");
}

// The header (arch, options) is read without a tensor: a file whose tensors are unusable still
// says what it is, as ablate's label check needs.
TEST(WeightsFile, HeaderIsReadWithoutLoadingTensors) {
  hdc::test::TempDir dir;
  EditableCopy f(dir, kTdc);
  f.remove("/tensors/final.3.bias");
  f.add_int("/tensors/final.3.bias", 1);
  f.close();
  const hdc::model::WeightsHeader header = hdc::model::read_weights_header(f.path());
  EXPECT_EQ(header.arch, "tdcnet");
  EXPECT_EQ(header.config.at("embed_dim"), 8);
  EXPECT_CONTAINS(load_error(f.path()), "is not floating point");
}

TEST(WeightsFile, RecomputedBuffersAreIgnored) {
  hdc::test::TempDir dir;
  EditableCopy f(dir, kTdc);
  f.add_int("/tensors/encoder.layers.0.blocks.0.attn.relative_position_index", 4);
  f.add_float("/tensors/encoder.layers.0.blocks.1.attn_mask", {2, 2});
  f.close();
  EXPECT_NO_THROW(Model::load(f.path()));
}

TEST(WeightsFile, UnknownArch) {
  hdc::test::TempDir dir;
  EditableCopy f(dir, kTdc);
  f.set_string_attribute("arch", "resnet50");
  f.close();
  EXPECT_CONTAINS(load_error(f.path()), "unknown arch 'resnet50'");
}

TEST(WeightsFile, WrongFormatAttribute) {
  hdc::test::TempDir dir;
  EditableCopy f(dir, kTdc);
  f.set_string_attribute("hdc_format", "something-else");
  f.close();
  EXPECT_CONTAINS(load_error(f.path()), "'hdc_format'");
}

TEST(WeightsFile, MissingConfigField) {
  hdc::test::TempDir dir;
  EditableCopy f(dir, kTdc);
  f.edit_config([](nlohmann::json& c) { c.erase("depths"); });
  f.close();
  EXPECT_CONTAINS(load_error(f.path()), "config field 'depths' is missing");
}

TEST(WeightsFile, WrongConfigType) {
  hdc::test::TempDir dir;
  EditableCopy f(dir, kTdc);
  f.edit_config([](nlohmann::json& c) { c["window_size"] = "seven"; });
  f.close();
  EXPECT_CONTAINS(load_error(f.path()), "config field 'window_size' is not an integer");
}

TEST(WeightsFile, MissingBatchNormEps) {
  hdc::test::TempDir dir;
  EditableCopy f(dir, kTdc);
  f.edit_config([](nlohmann::json& c) { c["bn_eps"].erase("final.1"); });
  f.close();
  EXPECT_CONTAINS(load_error(f.path()), "BatchNorm 'final.1'");
}

TEST(WeightsFile, ConfigThatDisagreesWithTensors) {
  // A wider config than the tensors: shapes are reported against the config.
  hdc::test::TempDir dir;
  EditableCopy f(dir, kTdc);
  f.edit_config([](nlohmann::json& c) { c["decoder_width"] = 32; });
  f.close();
  EXPECT_CONTAINS(
      load_error(f.path()),
      "tensor 'decoder.up1.up_net.0.weight' has shape (64, 16, 2, 2), expected (64, 32, 2, 2)");
}

TEST(WeightsFile, ReadsGoldenGroup) {
  const auto g = read_tensor_group(golden(kTdc), "/golden");
  ASSERT_EQ(g.count("rgb"), 1u);
  EXPECT_EQ(g.at("rgb").shape(), (std::vector<std::int64_t>{1, 3, 240, 320}));
  EXPECT_EQ(g.at("pred").shape(), (std::vector<std::int64_t>{1, 240, 320}));
}

TEST(ModelInput, BadShapesAreRefused) {
  Model m = Model::load(golden(kTdc));
  EXPECT_THROW(m.forward(Tensor({1, 4, 64, 64}), Tensor({1, 64, 64})), ModelError);
  EXPECT_THROW(m.forward(Tensor({1, 3, 64, 64}), Tensor({1, 64, 65})), ModelError);
  Tensor rgb({1, 3, 64, 64}, 0.5f);
  rgb[7] = std::nanf("");
  EXPECT_THROW(m.forward(rgb, Tensor({1, 64, 64})), ModelError);
  // Too small for the 7x7 reflect padding at 1/16 scale: a clear error, not a crash.
  EXPECT_THROW(m.forward(Tensor({1, 3, 32, 32}), Tensor({1, 32, 32})), ModelError);
}

TEST(ModelInput, NanDepthIsAHole) {
  Model m = Model::load(golden(kTdc));
  m.set_threads(1);
  Tensor rgb({1, 3, 64, 64}, 0.5f), zero({1, 64, 64}, 1.0f);
  zero[100] = 0.0f;
  Tensor nan = zero;
  nan[100] = std::nanf("");
  EXPECT_EQ(m.forward(rgb, zero).to_vector(), m.forward(rgb, nan).to_vector());
}

}  // namespace
}  // namespace hdc::model
