// Internal to lib/io: helpers shared by the dataset readers. Not part of the public interface.
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "io/dataset.h"
#include "io/frame.h"

namespace hdc::io::detail {

// Parses a JSON file; IoError naming it when missing or malformed.
nlohmann::json read_json(const std::filesystem::path& path);
nlohmann::json parse_json(const std::string& text, const std::string& name);

// The value at `key` of a JSON object; IoError naming file and key if absent.
const nlohmann::json& require_key(const nlohmann::json& object, const std::string& key,
                                  const std::string& file);

// Every image of the frame has the RGB's size (the GT depth's when RGB was not loaded), and the
// mask/depths are the documented types; IoError naming the first file that disagrees.
void check_frame_consistency(const Frame& frame);

// Intrinsics must be finite with positive focal lengths and a known resolution.
void check_intrinsics(const Intrinsics& k, const std::string& file);

}  // namespace hdc::io::detail
