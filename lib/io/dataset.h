// A dataset: an index of frames built at open time (ids and file paths only), with pixel data
// loaded lazily, one frame at a time, by index or by id.
#pragma once

#include <cstddef>
#include <filesystem>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

#include "io/frame.h"

namespace hdc::io {

// What a user selects: a reader (io/dataset_registry.h lists them), its root folder and the
// selection options it takes. An option left unset (empty for subsets) was not given: the
// reader's default applies. An option given to a reader that does not take it is an error
// (check_dataset_options), never ignored.
struct DatasetOptions {
  std::string dataset;                // a registered reader's name (--dataset)
  std::filesystem::path root;         // the dataset's folder (datasets.md: what it holds)
  std::optional<std::string> split;   // --split, e.g. TransCG's train | test | all
  std::optional<std::string> camera;  // --camera, e.g. TransCG's d435 | l515 | both
  std::vector<std::string> subsets;   // --subset, e.g. ClearGrasp's {"real-val/d435"}
};

// Which parts of a frame to decode. rgb = false leaves Frame::rgb empty (scoring-only runs do
// not need it); sizes and intrinsics then come from the depth maps.
struct LoadParts {
  bool rgb = true;
};

// Everything known about a frame without decoding its pixels.
struct FrameRecord {
  std::string id;
  std::string camera;
  std::string scene_type;
  std::string split;  // TransCG: "train" | "test"; ClearGrasp: "real-test" | "real-val" |
                      // "synthetic-val" | "synthetic-test"
  std::vector<std::string> objects;  // TransCG: the scene's model_list (object ids); else empty
  FrameSources sources;
};

class Dataset {
 public:
  virtual ~Dataset() = default;

  virtual std::string name() const = 0;  // its reader's name (DatasetReaderInfo::name)
  virtual std::size_t size() const = 0;
  virtual const FrameRecord& record(std::size_t index) const = 0;
  // Decodes the selected parts of one frame: fills the header from record(index), checks that
  // every listed source file is there (an RGB file too when it is not decoded: a frame is whole
  // or an error), lets the reader decode the pixels (decode_pixels), names the frame in any
  // error, checks that the parts agree in size and scales the intrinsics to the frame.
  // Thread-safe: frames may be loaded concurrently. Throws IoError.
  Frame load(std::size_t index, const LoadParts& parts) const;
  // Decodes the whole frame.
  Frame load(std::size_t index) const { return load(index, LoadParts{}); }

  // Index of the frame with this id, if the dataset has it (a hash lookup; thread-safe).
  std::optional<std::size_t> find(std::string_view id) const;
  // Loads the frame with this id; throws IoError if the dataset has no such frame.
  Frame load(std::string_view id, const LoadParts& parts = {}) const;
  // Disambiguates string literals: load("scene1/0/d435") is a lookup by id.
  Frame load(const char* id, const LoadParts& parts = {}) const {
    return load(std::string_view(id), parts);
  }

 protected:
  // The reader's part of load(): decode the selected parts into `frame` (whose header and
  // sources are filled) and set frame.intrinsics at the resolution they are given in.
  virtual void decode_pixels(std::size_t index, const LoadParts& parts, Frame& frame) const = 0;
  // Runs after the consistency check (e.g. edits that need matching sizes). Default: nothing.
  virtual void after_check(std::size_t index, Frame& frame) const;

 private:
  mutable std::once_flag ids_once_;
  mutable std::unordered_map<std::string, std::size_t> ids_;
};

// Opens a dataset and builds its index: checks the options against the reader registry
// (check_dataset_options), fills in the reader's defaults and calls its open function. Throws
// IoError naming the file or option at fault (unknown reader, an option the reader does not
// take, unknown split or camera, missing metadata, empty selection, ...).
std::unique_ptr<Dataset> open_dataset(const DatasetOptions& options);

}  // namespace hdc::io
