// The alignment check's JSON forms, every field, doubles exactly (non-finite ones as the strings
// "nan", "inf", "-inf"): one frame's result (the line format of alignment_frames.jsonl, from
// which a resumed or merged `hdc-eval align` rebuilds its report byte for byte) and the check
// options (alignment.json's `thresholds` and `options`, and the align run's fingerprint).
#pragma once

#include <string>

#include <nlohmann/json.hpp>

#include "calib/frame_alignment.h"
#include "io/intrinsics.h"

namespace hdc::calib {

nlohmann::json to_json(const FrameAlignment& alignment);
// Throws CalibError naming `where` (file:line) and the field at fault.
FrameAlignment frame_alignment_from_json(const nlohmann::json& j, const std::string& where);

nlohmann::json to_json(const io::Intrinsics& intrinsics);
io::Intrinsics intrinsics_from_json(const nlohmann::json& j, const std::string& where);

// {thresholds {rot_deg, trans_mm, scale, px}, options {depth, edges, edge_maps, intrinsics}}:
// every field of AlignmentOptions.
nlohmann::json alignment_options_json(const AlignmentOptions& options);
// The inverse; throws CalibError naming `where` and the field at fault.
AlignmentOptions alignment_options_from_json(const nlohmann::json& j, const std::string& where);

// "ok" | "flagged" | "insufficient" | "not_converged" -> CheckStatus; CalibError otherwise.
CheckStatus check_status_from_string(const std::string& text, const std::string& where);

}  // namespace hdc::calib
