#include "core/units_mixups.h"

#include <cmath>
#include <sstream>

namespace hdc::core {
namespace {

constexpr UnitsMixUp kMixUps[] = {
    {0.001, "mm-vs-m", "millimetres, GT in metres"},
    {1000.0, "mm-vs-m", "metres, GT in millimetres"},
    {0.25, "L515-vs-D435", "L515 quarter-millimetres read with the D435 scale (1000 per metre)"},
    {4.0, "L515-vs-D435", "D435 millimetres read with the L515 scale (4000 per metre)"},
};

}  // namespace

std::span<const UnitsMixUp> known_units_mixups() { return kMixUps; }

const UnitsMixUp* find_units_mixup(double factor, double tolerance) {
  if (!(std::isfinite(factor) && factor > 0.0)) return nullptr;
  for (const UnitsMixUp& m : kMixUps)
    if (std::abs(std::log(factor / m.factor)) <= std::log(tolerance)) return &m;
  return nullptr;
}

std::string factor_text(double factor) {
  std::ostringstream s;
  s.precision(6);
  s << factor;
  return s.str();
}

}  // namespace hdc::core
