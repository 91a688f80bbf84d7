// The exception lib/core's file helpers throw. Libraries translate it into their own boundary
// type (io::IoError, reports::ReportsError) where they call these helpers.
#pragma once

#include "core/error.h"
#include <string>

namespace hdc::core {

class FileError : public hdc::Error {
 public:
  FileError(std::string file, std::string problem)
      : hdc::Error(file + ": " + problem),
        file_(std::move(file)),
        problem_(std::move(problem)) {}

  const std::string& file() const { return file_; }
  // The bare problem, without the file prefix.
  const std::string& problem() const { return problem_; }

 private:
  std::string file_;
  std::string problem_;
};

}  // namespace hdc::core
