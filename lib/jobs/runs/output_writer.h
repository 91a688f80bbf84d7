// The evaluation output folder (OUTDIR) contract that reports and other tools read:
// summary.json, per_frame.csv, summary.csv, frames.csv (docs/formats.md), every file written
// atomically (core/atomic_file.h).
#pragma once

#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>

#include "runs/evaluation.h"
#include "runs/provenance.h"
#include "runs/summary.h"

namespace hdc::runs {

// The run engine works in lib/metrics' terms (protocols, per-frame metrics, accumulators).
using namespace hdc::metrics;

// summary.json as a JSON value: to_json(make_summary(result, provenance)); its keys are the
// fields of runs::Summary (runs/summary.h, docs/formats.md).
nlohmann::json summary_json(const EvaluationResult& result, const Provenance& provenance);

// per_frame.csv: `method,frame_id,pixels,rmse,rel,mae,d105,d110,d125`, one row per scored
// (method, frame) in method then frame order; a frame with an empty object set has pixels 0 and
// empty metric cells; skipped frames have no row (they are listed in summary.json).
std::string per_frame_csv(const EvaluationResult& result);
// summary.csv: `method,frames,rmse,rel,mae,d105,d110,d125` (headline mean of per-frame values).
std::string summary_csv(const EvaluationResult& result);
// frames.csv: `frame_id,camera,scene_type,objects` for every evaluated frame (objects: the
// TransCG scene's object ids, space-separated; empty where the dataset lists none).
std::string frames_csv(const EvaluationResult& result);

// Writes the four files into `out_dir` (created if needed). Throws io::IoError.
void write_evaluation_outputs(const EvaluationResult& result, const Provenance& provenance,
                              const std::filesystem::path& out_dir);

// Formats a double with enough digits to round-trip (%.17g).
std::string format_number(double value);

}  // namespace hdc::runs
