// File names derived from user strings (method names, frame ids, run folders), one encoder for
// all of them: letters, digits, '.', '_' and '-' are kept, '/' becomes `slash`, anything else
// '-'. The encoding is readable but not one-to-one ("a+b" and "a-b" both give "a-b"), so the
// names that share a folder are checked up front (distinct_file_names), before any work.
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace hdc::core {

// The encoded text; `empty` where it would be empty.
std::string file_name_part(std::string_view text, char slash = '-', std::string_view empty = "_");

// Why `name` cannot name a method (its error maps, its group in predictions.h5), or "" when it
// can: empty, "." or "..", a '/' (an HDF5 path separator), or a control character.
std::string invalid_method_name(std::string_view name);

// The first two of `names` whose encodings are equal (file_name_part(name, slash)), if any.
std::optional<std::pair<std::string, std::string>> file_name_collision(
    const std::vector<std::string>& names, char slash = '-');

}  // namespace hdc::core
