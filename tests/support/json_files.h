// Reading and writing a whole JSON file in tests (header-only: the programs that include it
// link nlohmann_json).
#pragma once

#include <filesystem>
#include <fstream>

#include <nlohmann/json.hpp>

namespace hdc::test {

inline nlohmann::json read_json_file(const std::filesystem::path& p) {
  return nlohmann::json::parse(std::ifstream(p));
}
inline void write_json_file(const std::filesystem::path& p, const nlohmann::json& j) {
  std::ofstream(p) << j.dump();
}

}  // namespace hdc::test
