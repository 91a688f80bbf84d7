// The known depth-units mix-ups, one table for every check that looks for them (the alignment
// check's raw-vs-GT units, the evaluation's predictions-vs-GT sanity check): a depth map whose
// values must be multiplied by `factor` to match the GT.
#pragma once

#include <span>
#include <string>
#include <string_view>

namespace hdc::core {

struct UnitsMixUp {
  double factor;                 // GT / depth
  std::string_view cause;        // "mm-vs-m" | "L515-vs-D435"
  std::string_view unit_phrase;  // "<depth> in <unit_phrase>", e.g. "millimetres, GT in metres"
};

// x0.001, x1000 (millimetres vs metres), x0.25, x4 (L515 vs D435 depth scales).
std::span<const UnitsMixUp> known_units_mixups();

// The known mix-up whose factor is within a factor `tolerance` (> 1) of `factor`, or nullptr.
const UnitsMixUp* find_units_mixup(double factor, double tolerance);

// "0.001", "1000", "0.25", "4": a factor as the reports spell it (6 significant digits).
std::string factor_text(double factor);

}  // namespace hdc::core
