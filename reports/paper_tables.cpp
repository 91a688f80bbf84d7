#include "reports/paper_tables.h"

#include <nlohmann/json.hpp>

#include "reports/error.h"

namespace hdc::reports {
namespace detail {
extern const char* const kPaperTablesJson;
}

namespace {

constexpr const char* kDataFile = "reports/data/paper_tables.json (compiled in)";

const nlohmann::json& data() {
  static const nlohmann::json json = [] {
    try {
      return nlohmann::json::parse(detail::kPaperTablesJson);
    } catch (const nlohmann::json::exception& e) {
      throw ReportsError(kDataFile, std::string("invalid JSON: ") + e.what());
    }
  }();
  return json;
}

MetricValues values_of(const nlohmann::json& row) {
  const auto& v = row.at("values");
  if (!v.is_array() || v.size() != kMetricCount)
    throw ReportsError(kDataFile,
                       "a row's values must hold " + std::to_string(kMetricCount) + " numbers");
  MetricValues values;
  for (std::size_t m = 0; m < kMetricCount; ++m) values[m] = v[m].get<double>();
  return values;
}

std::string ablation_label(bool smfm, bool btmfm) {
  if (smfm && btmfm) return "HDCNet (SMFM + BTMFM)";
  if (smfm) return "w/o BTMFM";
  if (btmfm) return "w/o SMFM";
  return "w/o SMFM, w/o BTMFM";
}

}  // namespace

std::vector<std::string> reported_table_keys() {
  std::vector<std::string> keys;
  for (auto it = data().at("tables").begin(); it != data().at("tables").end(); ++it)
    keys.push_back(it.key());
  return keys;
}

ReportedTable reported_table(const std::string& key) {
  const auto& tables = data().at("tables");
  auto it = tables.find(key);
  if (it == tables.end()) {
    std::string known;
    for (const auto& k : reported_table_keys()) known += (known.empty() ? "" : ", ") + k;
    throw ReportsError("unknown reported table '" + key + "' (known: " + known + ")");
  }
  ReportedTable table;
  table.key = key;
  table.title = it->at("title").get<std::string>();
  table.paper_table = it->at("hdcnet_table").get<std::string>();
  for (const auto& row : it->at("rows")) {
    ReportedRow r;
    r.method = row.at("method").get<std::string>();
    const auto& original = row.at("original_paper");
    r.source = original.is_string()
                   ? original.get<std::string>() + ", as reported in " + table.paper_table
                   : r.method + " (original paper not identified here), as reported in " +
                         table.paper_table;
    r.values = values_of(row);
    table.rows.push_back(std::move(r));
  }
  return table;
}

ReportedTable reported_ablation() {
  const auto& ablation = data().at("ablation");
  ReportedTable table;
  table.key = "ablation";
  table.title = ablation.at("title").get<std::string>();
  table.paper_table = ablation.at("hdcnet_table").get<std::string>();
  for (const auto& row : ablation.at("rows")) {
    ReportedRow r;
    r.smfm = row.at("smfm").get<bool>();
    r.btmfm = row.at("btmfm").get<bool>();
    r.method = ablation_label(*r.smfm, *r.btmfm);
    r.source = "HDCNet (Xie et al.), " + table.paper_table;
    r.values = values_of(row);
    table.rows.push_back(std::move(r));
  }
  return table;
}

}  // namespace hdc::reports
