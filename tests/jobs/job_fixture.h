// A small synthetic TransCG dataset shared by the job tests (written once per test program).
#pragma once

#include <filesystem>
#include <string>

#include "io/dataset.h"
#include "support/test_support.h"  // read_text, TempDir

namespace hdc::test {

// 2 scenes x 2 perspectives at 320x240 (7 frames: one L515 view is missing by design).
const io::DatasetOptions& small_transcg();

// data/demo-weights/<name> in the source tree.
std::filesystem::path demo_weights(const std::string& name);

}  // namespace hdc::test
