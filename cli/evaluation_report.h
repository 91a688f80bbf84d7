// The main job's own report: the error-map gallery and report.html (with its tables) written
// into the evaluation's OUTDIR right after the metrics outputs.
#pragma once

#include <filesystem>
#include <memory>
#include <vector>

#include "io/dataset.h"
#include "metrics/predictor.h"
#include "metrics/protocol.h"

namespace hdc::cli {

// Reads OUTDIR's metrics outputs back (so the report shows exactly what was written), renders
// each method's worst frames plus a few fixed frames to OUTDIR/error_maps/, and writes the
// report files (reports/report.h) into OUTDIR.
void write_evaluation_report(const io::Dataset& dataset,
                             const std::vector<std::unique_ptr<metrics::Predictor>>& methods,
                             const metrics::Protocol& protocol, const std::filesystem::path& out);

}  // namespace hdc::cli
