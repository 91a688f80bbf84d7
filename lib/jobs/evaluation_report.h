// The report of an evaluation (the main job, merge): the error-map gallery and report.html (with
// its tables) written into the evaluation's OUTDIR right after the metrics outputs.
#pragma once

#include <filesystem>

#include "io/dataset.h"
#include "metrics/evaluation.h"
#include "metrics/protocol.h"
#include "metrics/provenance.h"
#include "metrics/run_record.h"
#include "reports/report.h"

namespace hdc::jobs {

// Renders each method's worst frames plus a few fixed frames to OUTDIR/error_maps/ and writes
// the report files (reports/report.h) into OUTDIR, from the in-memory `result` and `provenance`
// just written there (metrics::write_evaluation_outputs; nothing is read back). `run` is the
// run's fingerprint (its methods and kept predictions, metrics/run_record.h): kept predictions
// are read back from OUTDIR/predictions.h5 (models are not run again), the built-in methods are
// recomputed for the panels and stored predictions re-read.
void write_evaluation_report(const io::Dataset& dataset, const metrics::RunFingerprint& run,
                             const metrics::Protocol& protocol,
                             const metrics::EvaluationResult& result,
                             const metrics::Provenance& provenance,
                             const std::filesystem::path& out,
                             const reports::ReportOptions& options);

}  // namespace hdc::jobs
