#include "reports/error.h"

namespace hdc::reports {

ReportsError::ReportsError(const std::string& file, const std::string& what)
    : hdc::Error((file.empty() ? std::string("<no file>") : file) + ": " + what) {}

ReportsError::ReportsError(const std::string& what) : hdc::Error(what) {}

}  // namespace hdc::reports
