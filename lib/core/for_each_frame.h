// The parallel loop over a dataset's frames (alignment checks, dataset facts, overlays): body(i)
// for every i in [0, count) on a TBB arena of `threads` workers (0 = all cores), in any order.
// A failure is reported deterministically: the exception of the lowest failing index is
// rethrown once the loop is done, whatever order the threads ran in (indices above a known
// failure are not started, every index below it is), so the error names the first bad frame in
// dataset order, as a sequential loop would.
#pragma once

#include <cstddef>
#include <functional>

namespace hdc::core {

void for_each_frame(std::size_t count, int threads, const std::function<void(std::size_t)>& body);

}  // namespace hdc::core
