#include "cli/number_options.h"

#include <charconv>
#include <cstdint>
#include <string>

namespace hdc::cli {

CLI::Validator unsigned_integer() {
  return CLI::Validator(
      [](std::string& text) -> std::string {
        std::uint64_t value = 0;
        const char* end = text.data() + text.size();
        const auto [at, ec] = std::from_chars(text.data(), end, value);
        if (text.empty() || ec == std::errc::invalid_argument || at != end)
          return "'" + text + "' is not a whole number >= 0";
        if (ec == std::errc::result_out_of_range)
          return "'" + text + "' is beyond the largest value, 18446744073709551615";
        return "";
      },
      "UINT64");
}

}  // namespace hdc::cli
