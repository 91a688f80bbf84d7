// The one exception type that crosses the io library boundary.
#pragma once

#include "core/error.h"
#include <string>

namespace hdc::io {

// Raised for every problem with input data: a missing or unreadable file, a corrupt image, a
// wrong bit depth, a missing metadata key, an empty split. The message always names the file
// (and the frame id or field where known) so the CLI can print it as one readable line.
class IoError : public hdc::Error {
 public:
  IoError(std::string file, std::string what, std::string frame_id = {}, std::string field = {});

  const std::string& file() const { return file_; }
  const std::string& frame_id() const { return frame_id_; }
  const std::string& field() const { return field_; }
  // The bare problem, without the file/frame/field prefix.
  const std::string& problem() const { return problem_; }

 private:
  std::string file_;
  std::string frame_id_;
  std::string field_;
  std::string problem_;
};

}  // namespace hdc::io
