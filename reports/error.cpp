#include "reports/error.h"

namespace hdc::reports {

ReportsError::ReportsError(const std::string& file, const std::string& what)
    : std::runtime_error((file.empty() ? std::string("<no file>") : file) + ": " + what) {}

ReportsError::ReportsError(const std::string& what) : std::runtime_error(what) {}

}  // namespace hdc::reports
