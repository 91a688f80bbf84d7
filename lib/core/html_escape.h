// HTML escaping, shared by the evaluation report (reports/) and the alignment report (lib/calib).
#pragma once

#include <string>
#include <string_view>

namespace hdc::core {

// & < > " ' -> entities; safe in element content and in quoted attributes.
std::string html_escape(std::string_view text);

}  // namespace hdc::core
