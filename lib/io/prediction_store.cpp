#include "io/prediction_store.h"

#include <hdf5.h>
#include <libdeflate.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cstring>
#include <memory>
#include <optional>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/hdf5_handle.h"
#include "io/atomic_file.h"
#include "io/error.h"
#include "io/image.h"
#include "io/npy.h"
#include "io/stale_temp_files.h"

namespace hdc::io {
namespace {

using core::Hdf5Handle;
using core::Hdf5Lock;

// A stored prediction larger than this many values is refused before anything is allocated (the
// image readers' limit): a corrupt or hostile store must not ask for terabytes.
constexpr unsigned long long kMaxValues = 1ULL << 28;

// "/" + id, built with append: GCC 12 warns falsely (-Wrestrict) on "/" + std::string.
std::string slash(const std::string& id) {
  std::string p(1, '/');
  p.append(id);
  return p;
}

struct CompressorDeleter {
  void operator()(libdeflate_compressor* c) const { libdeflate_free_compressor(c); }
};

// One prediction's chunk as HDF5's shuffle + deflate(1) filters would store it: the bytes of
// the float32 values grouped by significance, then a zlib stream. Compressed here with
// libdeflate, about 3x faster than the zlib that HDF5's filter calls, and written with
// H5Dwrite_chunk; any HDF5 reader decodes it through the standard filters.
std::vector<unsigned char> shuffled_deflated(const float* values, std::size_t count) {
  static_assert(std::endian::native == std::endian::little, "the datasets are stored as F32LE");
  thread_local std::unique_ptr<libdeflate_compressor, CompressorDeleter> compressor{
      libdeflate_alloc_compressor(1)};
  thread_local std::vector<unsigned char> shuffled;
  const std::size_t bytes = count * sizeof(float);
  shuffled.resize(bytes);
  const auto* in = reinterpret_cast<const unsigned char*>(values);
  for (std::size_t b = 0; b < sizeof(float); ++b) {
    unsigned char* out = shuffled.data() + b * count;
    for (std::size_t i = 0; i < count; ++i) out[i] = in[i * sizeof(float) + b];
  }
  std::vector<unsigned char> packed;
  if (!compressor) return packed;
  packed.resize(libdeflate_zlib_compress_bound(compressor.get(), bytes));
  const std::size_t size = libdeflate_zlib_compress(compressor.get(), shuffled.data(), bytes,
                                                    packed.data(), packed.size());
  packed.resize(size);  // 0: the caller reports the failure
  return packed;
}

void check_id(const std::string& id, const std::string& where) {
  if (id.empty() || id.front() == '/' || id.find("..") != std::string::npos ||
      id.find('\\') != std::string::npos) {
    throw IoError(where, "invalid frame id '" + id + "'", id);
  }
}

// ": <OS reason>" from the HDF5 error stack, or empty (call under the lock).
std::string with_detail() {
  const std::string detail = core::hdf5_error_detail();
  return detail.empty() ? std::string() : ": " + detail;
}

bool is_hdf5_name(const std::filesystem::path& p) {
  const std::string ext = p.extension().string();
  return ext == ".h5" || ext == ".hdf5";
}

// Drops leading 1-sized axes: (1, H, W) and (1, 1, H, W) are what batch-first code saves.
std::array<std::int64_t, 2> image_shape(std::vector<std::int64_t> shape, const std::string& file,
                                        const std::string& id) {
  while (shape.size() > 2 && shape.front() == 1) shape.erase(shape.begin());
  if (shape.size() != 2 || shape[0] <= 0 || shape[1] <= 0) {
    std::string text;
    for (auto s : shape) text += (text.empty() ? "" : ", ") + std::to_string(s);
    throw IoError(file, "prediction must be a 2-D array (H, W), got shape (" + text + ")", id);
  }
  return {shape[0], shape[1]};
}

class FolderSource final : public PredictionSource {
 public:
  explicit FolderSource(std::filesystem::path root) : PredictionSource(std::move(root)) {}

  bool contains(const std::string& id) const override { return !candidates(id).empty(); }

  std::string location(const std::string& id) const override {
    const auto c = candidates(id);
    return c.empty() ? (path() / (id + ".{png,exr,npy}")).string() : c.front().string();
  }

  std::vector<std::filesystem::path> files(const std::string& id) const override {
    return candidates(id);
  }

  cv::Mat read(const std::string& id) const override {
    check_id(id, path().string());
    const auto c = candidates(id);
    if (c.empty()) {
      throw IoError((path() / (id + ".{png,exr,npy}")).string(), "no prediction for this frame",
                    id);
    }
    if (c.size() > 1) {
      throw IoError(c.front().string(),
                    "ambiguous prediction: also " + c[1].filename().string() + " exists", id);
    }
    const std::filesystem::path& file = c.front();
    const std::string ext = file.extension().string();
    try {
      if (ext == ".npy") {
        NpyArray a = read_npy(file);
        const auto hw = image_shape(a.shape, file.string(), id);
        cv::Mat m(static_cast<int>(hw[0]), static_cast<int>(hw[1]), CV_32FC1, a.data.data());
        return m.clone();
      }
      // PNG: uint16 millimetres; EXR: float metres (the scale does not apply to float files).
      return read_depth(file, kMillimetres);
    } catch (const IoError& e) {
      if (!e.frame_id().empty()) throw;
      throw IoError(e.file(), e.problem(), id, e.field());
    }
  }

 private:
  std::vector<std::filesystem::path> candidates(const std::string& id) const {
    std::vector<std::filesystem::path> found;
    if (id.empty()) return found;
    std::error_code ec;
    for (const char* ext : {".npy", ".exr", ".png"}) {
      std::filesystem::path p = path() / (id + ext);
      if (std::filesystem::is_regular_file(p, ec)) found.push_back(std::move(p));
    }
    return found;
  }
};

constexpr const char* kMethodsAttribute = "hdc_methods";

// The root attribute listing a multi-method store's methods (nullopt: a single-method store).
// Caller holds the lock.
std::optional<std::vector<std::string>> read_methods_attribute(hid_t file,
                                                               const std::string& where) {
  if (H5Aexists(file, kMethodsAttribute) <= 0) return std::nullopt;
  Hdf5Handle attr(H5Aopen(file, kMethodsAttribute, H5P_DEFAULT), H5Aclose);
  Hdf5Handle type(attr.ok() ? H5Aget_type(attr.get()) : -1, H5Tclose);
  Hdf5Handle space(attr.ok() ? H5Aget_space(attr.get()) : -1, H5Sclose);
  if (!type.ok() || H5Tget_class(type.get()) != H5T_STRING || !space.ok() ||
      H5Sget_simple_extent_npoints(space.get()) != 1)
    throw IoError(where, std::string("attribute ") + kMethodsAttribute + " is not a string");
  std::string text;
  if (H5Tis_variable_str(type.get()) > 0) {
    // What h5py writes by default for a Python str.
    Hdf5Handle mem(H5Tcopy(H5T_C_S1), H5Tclose);
    H5Tset_size(mem.get(), H5T_VARIABLE);
    H5Tset_cset(mem.get(), H5Tget_cset(type.get()));
    char* buffer = nullptr;
    if (H5Aread(attr.get(), mem.get(), &buffer) < 0 || buffer == nullptr)
      throw IoError(where, std::string("cannot read attribute ") + kMethodsAttribute);
    text = buffer;
    H5free_memory(buffer);
  } else {
    text.assign(H5Tget_size(type.get()), '\0');
    if (H5Aread(attr.get(), type.get(), text.data()) < 0)
      throw IoError(where, std::string("cannot read attribute ") + kMethodsAttribute);
    text.resize(std::strlen(text.c_str()));
  }
  std::vector<std::string> methods;
  try {
    const nlohmann::json j = nlohmann::json::parse(text);
    for (const auto& m : j) methods.push_back(m.get<std::string>());
  } catch (const nlohmann::json::exception&) {
    throw IoError(where, std::string("attribute ") + kMethodsAttribute +
                             " is not a JSON array of method names");
  }
  return methods;
}

class Hdf5Source final : public PredictionSource {
 public:
  Hdf5Source(std::filesystem::path file, const std::string& method)
      : PredictionSource(std::move(file)) {
    Hdf5Lock lock;
    if (H5Fis_hdf5(path().c_str()) <= 0) {
      throw IoError(path().string(), "not a readable HDF5 file");
    }
    file_ = H5Fopen(path().c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
    if (file_ < 0) throw IoError(path().string(), "cannot open HDF5 file");
    try {
      if (const auto methods = read_methods_attribute(file_, path().string())) {
        std::string chosen;
        if (std::find(methods->begin(), methods->end(), method) != methods->end()) {
          chosen = method;
        } else if (methods->size() == 1) {
          chosen = methods->front();
        } else {
          std::string list;
          for (const auto& m : *methods) list += (list.empty() ? "" : ", ") + m;
          throw IoError(path().string(), "holds the predictions of " + list +
                                             (method.empty() ? std::string("; name one (NAME=FILE)")
                                                             : "; not of '" + method + "'"));
        }
        prefix_ = chosen + "/";
      }
    } catch (...) {
      H5Fclose(file_);
      throw;
    }
  }
  ~Hdf5Source() override {
    Hdf5Lock lock;
    H5Fclose(file_);
  }
  Hdf5Source(const Hdf5Source&) = delete;
  Hdf5Source& operator=(const Hdf5Source&) = delete;

  bool contains(const std::string& id) const override {
    Hdf5Lock lock;
    return is_dataset(prefix_ + id);
  }

  std::string location(const std::string& id) const override {
    return path().string() + ":" + slash(prefix_ + id);
  }

  std::vector<std::filesystem::path> files(const std::string&) const override { return {path()}; }

  cv::Mat read(const std::string& frame_id) const override {
    check_id(frame_id, path().string());
    return read_dataset(prefix_ + frame_id, frame_id);
  }

 private:
  cv::Mat read_dataset(const std::string& id, const std::string& frame_id) const {
    Hdf5Lock lock;
    if (!is_dataset(id)) throw IoError(path().string(), "no dataset " + slash(id), frame_id);
    Hdf5Handle dset(H5Dopen2(file_, slash(id).c_str(), H5P_DEFAULT), H5Dclose);
    if (!dset.ok()) throw IoError(path().string(), "cannot open dataset " + slash(id), frame_id);
    Hdf5Handle type(H5Dget_type(dset.get()), H5Tclose);
    if (!type.ok() || H5Tget_class(type.get()) != H5T_FLOAT) {
      throw IoError(path().string(), "dataset " + slash(id) + " is not floating point", frame_id);
    }
    Hdf5Handle space(H5Dget_space(dset.get()), H5Sclose);
    const int rank = space.ok() ? H5Sget_simple_extent_ndims(space.get()) : -1;
    if (rank < 0 || rank > 8)
      throw IoError(path().string(), "bad dataspace of " + slash(id), frame_id);
    std::vector<hsize_t> dims(static_cast<std::size_t>(rank));
    H5Sget_simple_extent_dims(space.get(), dims.data(), nullptr);
    // `id` already holds the method prefix: location() would add it twice.
    const std::string where = path().string() + ":" + slash(id);
    // Checked before anything is allocated (and before a dimension can overflow a signed type).
    unsigned long long values = 1;
    std::string declared;
    for (const hsize_t d : dims) {
      declared += (declared.empty() ? "" : "x") + std::to_string(d);
      values = (d != 0 && values > kMaxValues / d) ? kMaxValues + 1 : values * d;
    }
    if (values > kMaxValues)
      throw IoError(path().string(),
                    "dataset " + slash(id) + " declares " + declared +
                        " values, more than a prediction may hold (" + std::to_string(kMaxValues) +
                        "); corrupt store?",
                    frame_id);
    const auto hw =
        image_shape(std::vector<std::int64_t>(dims.begin(), dims.end()), where, frame_id);
    cv::Mat m(static_cast<int>(hw[0]), static_cast<int>(hw[1]), CV_32FC1);
    if (H5Dread(dset.get(), H5T_NATIVE_FLOAT, H5S_ALL, H5S_ALL, H5P_DEFAULT, m.ptr<float>()) < 0) {
      throw IoError(path().string(), "cannot read dataset " + slash(id), frame_id);
    }
    return m;
  }

  // True if every link along /a/b/c exists and the last is a dataset (caller holds the lock).
  bool is_dataset(const std::string& id) const {
    if (id.empty() || id.front() == '/') return false;
    std::size_t pos = 0;
    while (true) {
      pos = id.find('/', pos);
      const std::string prefix = slash(id.substr(0, pos));
      if (H5Lexists(file_, prefix.c_str(), H5P_DEFAULT) <= 0) return false;
      if (pos == std::string::npos) break;
      ++pos;
    }
    H5O_info_t info;
    if (H5Oget_info_by_name2(file_, slash(id).c_str(), &info, H5O_INFO_BASIC, H5P_DEFAULT) < 0) {
      return false;
    }
    return info.type == H5O_TYPE_DATASET;
  }

  hid_t file_ = -1;
  std::string prefix_;  // "<method>/" in a multi-method store
};

}  // namespace

std::unique_ptr<PredictionSource> PredictionSource::open(const std::filesystem::path& path,
                                                         const std::string& method) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) return std::make_unique<FolderSource>(path);
  if (std::filesystem::is_regular_file(path, ec)) {
    if (!is_hdf5_name(path)) {
      throw IoError(path.string(), "a prediction store is a folder or an .h5/.hdf5 file");
    }
    return std::make_unique<Hdf5Source>(path, method);
  }
  throw IoError(path.string(), "prediction store not found");
}

struct PredictionStoreWriter::Impl {
  explicit Impl(const std::filesystem::path& target) : temp(target) {}
  AtomicFile temp;
  hid_t file = -1;
};

PredictionStoreWriter::PredictionStoreWriter(std::filesystem::path target)
    : target_(std::move(target)) {
  if (!is_hdf5_name(target_)) {
    throw IoError(target_.string(), "prediction store file must end in .h5 or .hdf5");
  }
  // A run killed during its final write left its temporary store behind; nothing else will
  // ever remove it.
  remove_stale_temp_files(target_);
  impl_ = std::make_unique<Impl>(target_);
  Hdf5Lock lock;
  impl_->file = H5Fcreate(impl_->temp.temp_path().c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  if (impl_->file < 0) throw IoError(target_.string(), "cannot create HDF5 file" + with_detail());
}

PredictionStoreWriter::~PredictionStoreWriter() {
  if (impl_ && impl_->file >= 0) {
    Hdf5Lock lock;
    H5Fclose(impl_->file);
  }
  // impl_->temp removes the unfinished temporary file.
}

void PredictionStoreWriter::write(const std::string& id, const cv::Mat& metres) {
  check_id(id, target_.string());
  if (metres.empty() || metres.channels() != 1 ||
      (metres.depth() != CV_32F && metres.depth() != CV_64F)) {
    throw IoError(target_.string(), "prediction must be a non-empty 1-channel float image", id);
  }
  cv::Mat m;
  metres.convertTo(m, CV_32F);
  if (!m.isContinuous()) m = m.clone();
  const std::vector<unsigned char> chunk = shuffled_deflated(m.ptr<float>(), m.total());
  if (chunk.empty()) throw IoError(target_.string(), "cannot compress the prediction", id);
  std::lock_guard lock(mutex_);
  if (!impl_ || impl_->file < 0) throw IoError(target_.string(), "writer already finished", id);
  if (!written_.insert(id).second) {
    throw IoError(target_.string(), "prediction written twice", id);
  }
  Hdf5Lock h5lock;
  const std::array<hsize_t, 2> dims = {static_cast<hsize_t>(m.rows), static_cast<hsize_t>(m.cols)};
  Hdf5Handle space(H5Screate_simple(2, dims.data(), nullptr), H5Sclose);
  Hdf5Handle lcpl(H5Pcreate(H5P_LINK_CREATE), H5Pclose);
  H5Pset_create_intermediate_group(lcpl.get(), 1);
  Hdf5Handle dcpl(H5Pcreate(H5P_DATASET_CREATE), H5Pclose);
  H5Pset_chunk(dcpl.get(), 2, dims.data());
  H5Pset_shuffle(dcpl.get());
  H5Pset_deflate(dcpl.get(), 1);
  // No modification time in the dataset's header: the same predictions give the same bytes
  // (a rerun, a merge of shards, the Python Evaluator and the main job).
  H5Pset_obj_track_times(dcpl.get(), 0);
  Hdf5Handle dset(H5Dcreate2(impl_->file, slash(id).c_str(), H5T_IEEE_F32LE, space.get(),
                             lcpl.get(), dcpl.get(), H5P_DEFAULT),
                  H5Dclose);
  if (!dset.ok()) throw IoError(target_.string(), "cannot create dataset " + slash(id), id);
  // The chunk reaches the file when the dataset is closed: that is where a full disk shows.
  const std::array<hsize_t, 2> origin = {0, 0};
  if (H5Dwrite_chunk(dset.get(), H5P_DEFAULT, /*filters: all applied*/ 0, origin.data(),
                     chunk.size(), chunk.data()) < 0 ||
      !dset.close()) {
    throw IoError(target_.string(), "cannot write dataset " + slash(id) + with_detail(), id);
  }
}

void PredictionStoreWriter::set_methods(std::vector<std::string> methods) {
  std::lock_guard lock(mutex_);
  for (const auto& m : methods) check_id(m, target_.string());
  methods_ = std::move(methods);
  multi_method_ = true;
}

void PredictionStoreWriter::finish() {
  std::lock_guard lock(mutex_);
  if (!impl_ || impl_->file < 0) throw IoError(target_.string(), "writer already finished");
  {
    Hdf5Lock h5lock;
    if (multi_method_) {
      const std::string text = nlohmann::json(methods_).dump();
      Hdf5Handle type(H5Tcopy(H5T_C_S1), H5Tclose);
      H5Tset_size(type.get(), text.size() + 1);
      Hdf5Handle space(H5Screate(H5S_SCALAR), H5Sclose);
      Hdf5Handle attr(H5Acreate2(impl_->file, kMethodsAttribute, type.get(), space.get(),
                                 H5P_DEFAULT, H5P_DEFAULT),
                      H5Aclose);
      if (!attr.ok() || H5Awrite(attr.get(), type.get(), text.c_str()) < 0)
        throw IoError(target_.string(), std::string("cannot write attribute ") + kMethodsAttribute);
    }
    const herr_t status = H5Fclose(impl_->file);
    impl_->file = -1;
    if (status < 0)
      throw IoError(target_.string(), "cannot write the HDF5 file (closing " +
                                          impl_->temp.temp_path().filename().string() + " failed" +
                                          with_detail() + "); nothing was written");
  }
  impl_->temp.commit();
}

}  // namespace hdc::io
