// Stores of per-frame depth predictions, keyed by frame id: what the main job scores and what
// `--save-predictions` (and later model inference) writes.
#pragma once

#include <filesystem>
#include <memory>
#include <mutex>
#include <opencv2/core.hpp>
#include <set>
#include <string>
#include <vector>

namespace hdc::io {

// Read side. Two layouts:
//  - a folder holding one file per frame, named by frame id (ids contain '/', i.e. sub-folders):
//    `<id>.png` (16-bit, millimetres), `<id>.exr` (float or half, metres, channel R/Y/first) or
//    `<id>.npy` (float32/float64 metres, shape (H, W), leading 1-sized axes allowed). A frame with
//    more than one of these files is an error (which one would be meant is ambiguous).
//  - an HDF5 file (`.h5` / `.hdf5`) with one 2-D float dataset per frame id, path = frame id
//    (e.g. `/scene12/3/d435`); or, in a multi-method store (what the main job writes as
//    OUTDIR/predictions.h5), path = `/<method>/<frame id>` with the root attribute
//    `hdc_methods` (a JSON array of the method names) saying so.
// Any resolution; the protocol resizes. Non-finite / negative stored values are kept as they are
// for .npy and HDF5, and become 0 for images (io/image.h); either way they score as failures.
// Thread-safe: read() may be called concurrently.
class PredictionSource {
 public:
  virtual ~PredictionSource() = default;

  // Opens a folder or an HDF5 file. Throws IoError naming the path if it does not exist or is
  // not a readable store.
  // In a multi-method store `method` picks the method's predictions; empty (or not in the
  // store) is accepted where the store holds a single method, otherwise an IoError lists them.
  static std::unique_ptr<PredictionSource> open(const std::filesystem::path& path,
                                                const std::string& method = {});

  virtual bool contains(const std::string& id) const = 0;
  // CV_32FC1 metres at the stored resolution. Throws IoError naming the file (and the frame)
  // when the prediction is missing, unreadable or not a 2-D float array.
  virtual cv::Mat read(const std::string& id) const = 0;
  // Where the prediction of `id` lives (file, or `file.h5:/id`), for messages.
  virtual std::string location(const std::string& id) const = 0;
  // The files the prediction of `id` is read from, so that a resumed run notices when they
  // change (io/input_fingerprint.h): in a folder the frame's file (none when it has none, two
  // when it is ambiguous), for HDF5 the store file itself. Never throws.
  virtual std::vector<std::filesystem::path> files(const std::string& id) const = 0;

  const std::filesystem::path& path() const { return path_; }

 protected:
  explicit PredictionSource(std::filesystem::path path) : path_(std::move(path)) {}

 private:
  std::filesystem::path path_;
};

// Write side: an HDF5 store, one float32 2-D dataset per frame id (shuffle + deflate compressed,
// one chunk per frame). The file is built under a temporary name beside the target and renamed
// into place by finish(); destroying the writer without finish() leaves no file behind.
// write() is thread-safe; writing an id twice is an error. With set_methods() the store is a
// multi-method store and ids are written as "<method>/<frame id>".
class PredictionStoreWriter {
 public:
  explicit PredictionStoreWriter(std::filesystem::path target);
  ~PredictionStoreWriter();
  PredictionStoreWriter(const PredictionStoreWriter&) = delete;
  PredictionStoreWriter& operator=(const PredictionStoreWriter&) = delete;

  // `metres`: CV_32FC1 (CV_64FC1 is converted). Throws IoError.
  void write(const std::string& id, const cv::Mat& metres);
  // Marks the store as a multi-method store holding these methods (root attribute hdc_methods,
  // written by finish()).
  void set_methods(std::vector<std::string> methods);
  // Closes the file and renames it over the target. Throws IoError.
  void finish();

  const std::filesystem::path& target() const { return target_; }

 private:
  struct Impl;
  std::filesystem::path target_;
  std::unique_ptr<Impl> impl_;
  std::mutex mutex_;
  std::set<std::string> written_;
  std::vector<std::string> methods_;
  bool multi_method_ = false;
};

}  // namespace hdc::io
