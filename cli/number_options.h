// Checks for numeric options that CLI11's own conversions accept too widely: an unsigned option
// given "-1" wraps to 2^64 - 1, and one beyond the range saturates, both silently.
#pragma once

#include <CLI/CLI.hpp>

namespace hdc::cli {

// Digits only, within 0 .. 2^64 - 1 (a seed, a count): "-1", "+3", "1e3" and overflowing
// values are refused with the option named.
CLI::Validator unsigned_integer();

}  // namespace hdc::cli
