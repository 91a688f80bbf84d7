// Minimal RFC 4180 CSV reading and writing for the evaluation folder's tables.
#pragma once

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "core/csv.h"

namespace hdc::reports {

struct CsvTable {
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;  // every row has header.size() cells

  // Index of a column; throws ReportsError naming `file` if absent.
  std::size_t column(std::string_view name, const std::string& file) const;
};

// Parses a whole CSV file (quoted fields, "" escapes, LF or CRLF). Throws ReportsError naming the
// file and line for a missing file, an empty file or a row with the wrong number of cells.
CsvTable read_csv(const std::filesystem::path& path);
// The same for CSV text; errors name `file`, the file the text is (or will be) in.
CsvTable parse_csv(const std::string& text, const std::string& file);

// Writing: the project's one CSV quoting (lib/core/csv.h).
using core::csv_field;
using core::csv_row;

}  // namespace hdc::reports
