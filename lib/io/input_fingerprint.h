// What a resumed run compares to notice that a finished frame's input files changed since it
// was scored (then the frame is scored again): size, modification time (ns) and inode of every
// file the frame is read from: the dataset's files and, for stored predictions, the prediction's
// file (io/prediction_store.h PredictionSource::files).
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "io/frame.h"

namespace hdc::io {

// One line of text, equal for two calls exactly when no source file of the frame was replaced,
// resized or modified in between (a missing file is part of the text). Never throws.
std::string input_fingerprint(const FrameSources& sources);

// The same for a list of files (e.g. where a stored prediction is read from); an empty list
// gives an empty text.
std::string input_fingerprint(const std::vector<std::filesystem::path>& files);

}  // namespace hdc::io
