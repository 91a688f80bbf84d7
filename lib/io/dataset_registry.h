// The dataset readers lib/io offers. Each reader is described by one registration
// (DatasetReaderInfo, listed in dataset_readers.cpp): its name, the selection options it takes
// with their values and defaults, its default protocol, what its frames carry and its open
// function. open_dataset dispatches through it, and the command line (choices, help, `hdc-eval
// info`'s listing), the run record and the Python module's reader classes are built from it.
// docs/adding-a-dataset.md walks through adding a reader.
#pragma once

#include <filesystem>
#include <memory>
#include <opencv2/core.hpp>
#include <string>
#include <string_view>
#include <vector>

#include "io/dataset.h"
#include "io/frame.h"

namespace hdc::io {

// The selection options of DatasetOptions; a reader takes any of them.
enum class DatasetOption { kSplit, kCamera, kSubsets };

// How an option is named to the user: on the command line (--split) or as a Python keyword
// (split=).
enum class OptionSpelling { kCommandLine, kPython };

// Every option, in DatasetOptions' order.
const std::vector<DatasetOption>& all_dataset_options();
// "--split" / "split", "--camera" / "camera", "--subset" / "subset".
std::string option_name(DatasetOption option, OptionSpelling spelling);

// One option a reader takes.
struct ReaderOption {
  DatasetOption option;
  std::string help;  // what it selects, e.g. "scenes of metadata.json's lists"
  // split, camera: the only values allowed. subsets: the top-level folders; a value is one of
  // them, alone or with one folder below it ("real-val" or "real-val/d435").
  std::vector<std::string> values;
  // split, camera: the value taken when the option is not given. subsets: empty (not given =
  // every top-level folder present).
  std::string default_value;
};

// What the frames of a reader carry (Frame's parts), for `hdc-eval info`'s listing and the docs.
struct FrameContents {
  bool rgb = false;
  bool raw_depth = false;  // a sensor depth file for every frame
  bool gt_depth = false;
  bool mask = false;
  bool intrinsics = false;  // from the dataset's files (not assumed)
  bool objects = false;     // Frame::objects, the object ids of the frame's scene
  std::string note;         // what the flags cannot say, e.g. a derived input depth; may be empty
};

// Where a frame's GT surface normals are and how they are read (io/normals_reader.h); a reader
// without normals leaves both null.
struct GtNormalsFiles {
  // The frame's normals file, or empty with *reason set when the reader defines none for it.
  std::filesystem::path (*path)(const Frame& frame, std::string* reason) = nullptr;
  // Reads one normals file (CV_32FC3, OpenCV camera axes); IoError naming it.
  cv::Mat (*read)(const std::filesystem::path& file) = nullptr;
};

struct DatasetReaderInfo {
  std::string name;          // --dataset value, Dataset::name() and Frame::dataset: "transcg"
  std::string display_name;  // the Python class and messages: "TransCG"
  std::string description;   // one line: what the dataset is
  std::vector<ReaderOption> options;  // the options it takes, in the order they are listed
  std::string default_protocol;       // the metrics protocol used when none is named
  FrameContents frames;
  GtNormalsFiles gt_normals;
  // Opens the dataset; gets options that passed check_dataset_options, with defaults filled in.
  std::unique_ptr<Dataset> (*open)(const DatasetOptions& options) = nullptr;
};

// The registered readers, in registration order.
const std::vector<DatasetReaderInfo>& dataset_readers();
// Their names, in the same order.
std::vector<std::string> dataset_names();
// The reader with this name, or null.
const DatasetReaderInfo* dataset_reader(std::string_view name);
// The reader with this name; IoError listing the known names if there is none.
const DatasetReaderInfo& find_dataset_reader(std::string_view name);
// The reader's entry for `option`, or null when it does not take it.
const ReaderOption* find_option(const DatasetReaderInfo& reader, DatasetOption option);

// Whether the options set `option` (an empty subsets list is not given).
bool option_given(const DatasetOptions& options, DatasetOption option);

// Checks `options` against the registry: a known reader, no option it does not take, split and
// camera among its values, each subset one of its top-level folders alone or with one folder
// below it. Throws IoError naming the dataset root and the option with its value, e.g.
// "--camera l515: the cleargrasp reader takes no --camera option (its options: --subset)".
void check_dataset_options(const DatasetOptions& options,
                           OptionSpelling spelling = OptionSpelling::kCommandLine);
// `options` with the reader's defaults filled in for the options it takes and not given;
// unchanged for an unknown reader. Does not check.
DatasetOptions with_reader_defaults(const DatasetOptions& options);
// check_dataset_options, then with_reader_defaults.
DatasetOptions resolve_dataset_options(const DatasetOptions& options,
                                       OptionSpelling spelling = OptionSpelling::kCommandLine);

// One option for help texts: "<help>: train, test or all (default test)".
std::string describe_option(const ReaderOption& option);

}  // namespace hdc::io
