#include "io/input_fingerprint.h"

#include <sys/stat.h>

namespace hdc::io {
namespace {

// "size:mtime_s.mtime_ns:inode", or "missing".
std::string file_stamp(const char* file) {
  struct stat st {};
  if (::stat(file, &st) != 0) return "missing";
  return std::to_string(st.st_size) + ':' + std::to_string(st.st_mtim.tv_sec) + '.' +
         std::to_string(st.st_mtim.tv_nsec) + ':' + std::to_string(st.st_ino);
}

}  // namespace

std::string input_fingerprint(const FrameSources& sources) {
  std::string out;
  for (const std::string* file : {&sources.rgb, &sources.raw_depth, &sources.gt_depth,
                                  &sources.mask, &sources.intrinsics, &sources.metadata}) {
    if (!out.empty()) out += ';';
    if (!file->empty()) out += file_stamp(file->c_str());
  }
  return out;
}

std::string input_fingerprint(const std::vector<std::filesystem::path>& files) {
  std::string out;
  for (const std::filesystem::path& file : files) {
    if (!out.empty()) out += ';';
    out += file_stamp(file.c_str());
  }
  return out;
}

}  // namespace hdc::io
