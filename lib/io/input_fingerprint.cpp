#include "io/input_fingerprint.h"

#include <sys/stat.h>

namespace hdc::io {

std::string input_fingerprint(const FrameSources& sources) {
  std::string out;
  for (const std::string* file : {&sources.rgb, &sources.raw_depth, &sources.gt_depth,
                                  &sources.mask, &sources.intrinsics, &sources.metadata}) {
    if (!out.empty()) out += ';';
    if (file->empty()) continue;
    struct stat st {};
    if (::stat(file->c_str(), &st) != 0) {
      out += "missing";
      continue;
    }
    out += std::to_string(st.st_size) + ':' + std::to_string(st.st_mtim.tv_sec) + '.' +
           std::to_string(st.st_mtim.tv_nsec) + ':' + std::to_string(st.st_ino);
  }
  return out;
}

}  // namespace hdc::io
