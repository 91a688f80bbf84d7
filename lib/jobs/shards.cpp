#include "jobs/shards.h"

#include <charconv>
#include <set>
#include <string_view>
#include <system_error>

#include "jobs/error.h"

namespace hdc::jobs {
namespace fs = std::filesystem;

std::pair<std::size_t, std::size_t> parse_shard(const std::string& text) {
  if (text.empty()) return {0, 1};
  // Digits only (no sign, no space), each number within range: sscanf's %lu would take "-2" as
  // a huge N and saturate an overflowing one silently.
  const auto number = [&text](std::string_view digits) {
    std::size_t value = 0;
    const auto [end, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), value);
    if (digits.empty() || ec != std::errc() || end != digits.data() + digits.size())
      throw JobError("--shard '" + text + "': expected K/N with 1 <= K <= N, e.g. 2/8");
    return value;
  };
  const auto slash = text.find('/');
  if (slash == std::string::npos)
    throw JobError("--shard '" + text + "': expected K/N with 1 <= K <= N, e.g. 2/8");
  const std::string_view view(text);
  const std::size_t k = number(view.substr(0, slash)), n = number(view.substr(slash + 1));
  if (k < 1 || n < 1 || k > n)
    throw JobError("--shard '" + text + "': expected K/N with 1 <= K <= N, e.g. 2/8");
  return {k - 1, n};
}

void check_shard_set(const std::vector<ShardFolder>& shards, const fs::path& out) {
  if (shards.empty()) throw JobError("merge: no shard folder given");
  for (const ShardFolder& s : shards) {
    std::error_code ec;
    if (fs::equivalent(s.dir, out, ec))
      throw JobError("merge: --out " + out.string() + " is one of the inputs (" + s.dir.string() +
                     "); write the merged run to a new folder");
  }
  const ShardFolder& first = shards.front();
  std::set<std::size_t> indices;
  for (const ShardFolder& s : shards) {
    if (s.count != first.count)
      throw JobError(s.dir.string() + " is shard " + std::to_string(s.index) + "/" +
                     std::to_string(s.count) + ", " + first.dir.string() + " is of " +
                     std::to_string(first.count));
    if (!indices.insert(s.index).second)
      throw JobError(s.dir.string() + ": shard " + std::to_string(s.index) + "/" +
                     std::to_string(s.count) + " given twice");
  }
  for (std::size_t k = 1; k <= first.count; ++k)
    if (!indices.count(k))
      throw JobError("shard " + std::to_string(k) + "/" + std::to_string(first.count) +
                     " is missing");
}

}  // namespace hdc::jobs
