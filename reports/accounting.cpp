#include "reports/accounting.h"

#include <map>

namespace hdc::reports {
namespace {

// Skip reasons, grouped: the text after the frame/file prefix is too specific, so group by the
// whole message (one line per distinct message, with its count).
std::string skipped_text(const runs::SummaryMethod& method) {
  std::map<std::string, long long> reasons;
  for (const runs::SkippedFrame& s : method.skipped_frames) ++reasons[s.message];
  std::string out;
  for (const auto& [r, n] : reasons)
    out += (out.empty() ? "" : "; ") + r + " (" + std::to_string(n) + ")";
  return out;
}

}  // namespace

Accounting accounting(const runs::Summary& summary, const runs::SummaryMethod& method) {
  Accounting a;
  a.selected = summary.frames_selected;
  a.scored = method.summary.frames;
  a.empty = method.summary.empty_mask;
  a.skipped = method.skipped;
  a.invalid = method.summary.invalid_predictions;
  a.skipped_reasons = skipped_text(method);
  return a;
}

std::string accounting_note(const Accounting& a) {
  return std::to_string(a.selected) + " frames in the selection, " + std::to_string(a.scored) +
         " scored, " + std::to_string(a.empty) + " with an empty mask, " +
         std::to_string(a.skipped) + " skipped" +
         (a.skipped_reasons.empty() ? "" : " (" + a.skipped_reasons + ")") + ", " +
         std::to_string(a.invalid) + " invalid prediction pixels";
}

}  // namespace hdc::reports
