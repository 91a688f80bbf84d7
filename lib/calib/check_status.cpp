#include "calib/check_status.h"

namespace hdc::calib {

std::string_view to_string(CheckStatus status) {
  switch (status) {
    case CheckStatus::ok:
      return "ok";
    case CheckStatus::flagged:
      return "flagged";
    case CheckStatus::insufficient:
      return "insufficient";
    case CheckStatus::not_converged:
      return "not_converged";
  }
  return "unknown";
}

}  // namespace hdc::calib
