// Escaping for the output formats (HTML, LaTeX) and base64 for images embedded in report.html.
#pragma once

#include <string>
#include <string_view>

#include "core/html_escape.h"

namespace hdc::reports {

// & < > " ' -> entities (the project's one HTML escaping, lib/core/html_escape.h).
using core::html_escape;
// LaTeX special characters (\ & % $ # _ { } ~ ^) made literal.
std::string latex_escape(std::string_view text);
// Markdown table cell: '|' and '\' escaped, newlines -> spaces.
std::string markdown_escape(std::string_view text);
// RFC 4648 base64 with padding.
std::string base64_encode(std::string_view bytes);

}  // namespace hdc::reports
