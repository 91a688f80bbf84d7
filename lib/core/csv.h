// CSV field quoting (RFC 4180), the one writer-side spelling shared by every CSV the project
// writes (per_frame.csv, summary.csv, frames.csv, alignment.csv, the report's tables).
#pragma once

#include <string>
#include <string_view>
#include <vector>

namespace hdc::core {

// One field, quoted (with "" for each quote) if it contains a comma, quote, CR or LF; else as is.
std::string csv_field(std::string_view text);
// A row: fields quoted as above, joined with commas and terminated by '\n'.
std::string csv_row(const std::vector<std::string>& cells);

}  // namespace hdc::core
