// Outcome of one alignment check, and of a whole frame.
#pragma once

#include <string_view>

namespace hdc::calib {

enum class CheckStatus {
  ok,             // solved; within the thresholds (frame level) or simply solved (check level)
  flagged,        // solved, and a figure exceeds a threshold (frame level only)
  insufficient,   // too little valid data to estimate anything (never an exception)
  not_converged,  // the solver stopped without converging
};

// "ok" | "flagged" | "insufficient" | "not_converged" (the alignment.csv spelling).
std::string_view to_string(CheckStatus status);

}  // namespace hdc::calib
