#include "jobs/command_line.h"

#include <fstream>
#include <vector>

#include "runs/provenance.h"

namespace hdc::jobs {

std::string process_command_line() {
  std::ifstream in("/proc/self/cmdline", std::ios::binary);
  std::vector<std::string> parts;
  std::string part;
  while (std::getline(in, part, '\0')) parts.push_back(part);
  std::vector<const char*> argv;
  for (const auto& p : parts) argv.push_back(p.c_str());
  return runs::quoted_command_line(static_cast<int>(argv.size()), argv.data());
}

}  // namespace hdc::jobs
