// The one way a job records the command that started it (provenance in summary.json,
// alignment.json): this process's argv as the kernel saw it, shell-quoted so it can be pasted
// back (runs::quoted_command_line). A CLI11 callback cannot reach argv, hence /proc.
#pragma once

#include <string>

namespace hdc::jobs {

std::string process_command_line();

}  // namespace hdc::jobs
