// Whether a finished result is still current: a resubmitted Slurm task whose OUTDIR holds the
// complete result of the same command has nothing to do, unless an input file changed since.
#pragma once

#include <filesystem>
#include <vector>

#include "io/dataset.h"
#include "io/prediction_store.h"

namespace hdc::jobs {

// True when any file of the dataset's frames, or of the stored predictions for them, was
// modified at or after `time` (or cannot be read): conservative, since file times are coarser
// than a run.
bool inputs_modified_since(const io::Dataset& dataset,
                           const std::vector<const io::PredictionSource*>& stores,
                           std::filesystem::file_time_type time);

}  // namespace hdc::jobs
