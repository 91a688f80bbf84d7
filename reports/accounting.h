// Where every frame of a method went (every table states it): frames in the
// selection, scored, with an empty mask, skipped (with the reasons) and invalid prediction
// pixels. Used by the accounting table (reports/extra_tables.h) and under the main and
// ablation tables (reports/table.h).
#pragma once

#include <cstdint>
#include <string>

#include "runs/summary.h"

namespace hdc::reports {

struct Accounting {
  std::uint64_t selected = 0, scored = 0, empty = 0, skipped = 0, invalid = 0;
  std::string skipped_reasons;  // "message (N); ..." one entry per distinct message
};

Accounting accounting(const runs::Summary& summary, const runs::SummaryMethod& method);

// "12 frames in the selection, 11 scored, 1 with an empty mask, 0 skipped, 0 invalid
// prediction pixels" (the skip reasons in brackets after "skipped").
std::string accounting_note(const Accounting& a);

}  // namespace hdc::reports
