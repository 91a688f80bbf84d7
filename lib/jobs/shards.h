// Shards of a run (`--shard K/N`), for every job that shards: the option's parsing, and the
// check that the folders given to a merge are exactly the N shards of one run.
#pragma once

#include <cstddef>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

namespace hdc::jobs {

// "K/N" with 1 <= K <= N -> (K - 1, N); empty -> (0, 1). Throws JobError naming --shard.
std::pair<std::size_t, std::size_t> parse_shard(const std::string& text);

// One input of a merge: its folder and the shard it holds (1-based index of count).
struct ShardFolder {
  std::filesystem::path dir;
  std::size_t index = 0;
  std::size_t count = 0;
};

// Throws JobError naming the folder when the shards are of different counts, one is given twice
// or one is missing; also when `out` is one of them (a merge never writes over its inputs).
void check_shard_set(const std::vector<ShardFolder>& shards, const std::filesystem::path& out);

}  // namespace hdc::jobs
