// The report of an evaluation (the main job, merge): the error-map gallery and report.html (with
// its tables) written into the evaluation's OUTDIR right after the metrics outputs.
#pragma once

#include <filesystem>

#include "io/dataset.h"
#include "metrics/protocol.h"
#include "reports/report.h"
#include "runs/evaluation.h"
#include "runs/provenance.h"
#include "runs/run_record.h"

namespace hdc::jobs {

// Renders each method's worst frames plus a few fixed frames to OUTDIR/error_maps/ and writes
// the report files (reports/report.h) into OUTDIR, from the in-memory `result` and `provenance`
// just written there (runs::write_evaluation_outputs; nothing is read back). `run` is the
// run's fingerprint (its methods and kept predictions, runs/run_record.h): kept predictions
// are read back from OUTDIR/predictions.h5 (models are not run again), the built-in methods are
// recomputed for the panels and stored predictions re-read.
void write_evaluation_report(const io::Dataset& dataset, const runs::RunFingerprint& run,
                             const metrics::Protocol& protocol,
                             const runs::EvaluationResult& result,
                             const runs::Provenance& provenance, const std::filesystem::path& out,
                             const reports::ReportOptions& options);

}  // namespace hdc::jobs
