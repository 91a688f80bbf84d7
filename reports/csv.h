// Minimal RFC 4180 CSV reading and writing for the evaluation folder's tables.
#pragma once

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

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

// One field quoted if it contains a comma, quote, CR or LF.
std::string csv_field(std::string_view text);
// A row joined with commas and terminated by '\n'.
std::string csv_row(const std::vector<std::string>& cells);

}  // namespace hdc::reports
