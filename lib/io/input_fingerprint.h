// What a resumed run compares to notice that a finished frame's input files changed since it
// was scored (then the frame is scored again): size, modification time (ns) and inode of every
// file the frame is read from.
#pragma once

#include <string>

#include "io/frame.h"

namespace hdc::io {

// One line of text, equal for two calls exactly when no source file of the frame was replaced,
// resized or modified in between (a missing file is part of the text). Never throws.
std::string input_fingerprint(const FrameSources& sources);

}  // namespace hdc::io
