#include "core/file_names.h"

#include <cctype>
#include <map>

namespace hdc::core {

std::string file_name_part(std::string_view text, char slash, std::string_view empty) {
  std::string out;
  out.reserve(text.size());
  for (char c : text) {
    const bool kept =
        std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '_' || c == '-';
    out += c == '/' ? slash : kept ? c : '-';
  }
  return out.empty() ? std::string(empty) : out;
}

std::string invalid_method_name(std::string_view name) {
  if (name.empty()) return "a method needs a non-empty name";
  if (name == "." || name == "..")
    return "'" + std::string(name) + "' cannot name a method (it is a folder name)";
  for (char c : name) {
    if (c == '/')
      return "'" + std::string(name) +
             "': a method name cannot hold '/' (it names a group in "
             "predictions.h5 and its error-map files)";
    if (std::iscntrl(static_cast<unsigned char>(c)))
      return "a method name cannot hold a control character";
  }
  return "";
}

std::optional<std::pair<std::string, std::string>> file_name_collision(
    const std::vector<std::string>& names, char slash) {
  std::map<std::string, const std::string*> seen;
  for (const std::string& name : names) {
    const auto [it, fresh] = seen.emplace(file_name_part(name, slash), &name);
    if (!fresh && *it->second != name) return std::make_pair(*it->second, name);
  }
  return std::nullopt;
}

}  // namespace hdc::core
