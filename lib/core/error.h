// The root of every exception hdc-eval's libraries throw: a caller (the CLI, the Python module,
// a script embedding the libraries) catches hdc::Error for "hdc-eval refused or failed, and the
// message says why", and the per-library subclasses (core::FileError, io::IoError,
// metrics::MetricsError, model::ModelError, calib::CalibError, reports::ReportsError,
// jobs::JobError) where it cares which. Messages name the file, frame and field at fault.
#pragma once

#include <stdexcept>
#include <string>

namespace hdc {

class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& what) : std::runtime_error(what) {}
};

}  // namespace hdc
