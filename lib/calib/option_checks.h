// The bounds the options' invalid_reason() checks, one spelling for every message.
#pragma once

#include <cmath>
#include <string>

namespace hdc::calib {

// "" when value >= bound, else "<field>: <value> is below <bound>, <why>".
inline std::string at_least(const char* field, double value, double bound, const char* why) {
  if (std::isfinite(value) && value >= bound) return "";
  return std::string(field) + ": " + std::to_string(value) + " is below " + std::to_string(bound) +
         ", " + why;
}

// "" when value is a positive finite number.
inline std::string positive(const char* field, double value) {
  if (std::isfinite(value) && value > 0.0) return "";
  return std::string(field) + ": " + std::to_string(value) + " is not a positive number";
}

// The first non-empty reason.
inline std::string first_reason(std::initializer_list<std::string> reasons) {
  for (const std::string& r : reasons)
    if (!r.empty()) return r;
  return "";
}

}  // namespace hdc::calib
