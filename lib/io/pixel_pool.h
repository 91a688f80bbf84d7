// Internal to lib/io: recycles the pixel buffers of decoded images. A scoring run decodes
// frames of one size over and over; handing each multi-megabyte buffer back to the C library
// and asking the kernel for fresh zeroed pages for the next frame cost more CPU time (page
// faults) than unfiltering the PNGs. Buffers of released images are kept (core/buffer_pool.h),
// at most 96 MB idle, and reused for the next image of the same byte size.
#pragma once

#include <opencv2/core.hpp>

namespace hdc::io::detail {

// Allocates `m` (rows x cols of `type`, continuous) from the pool; the buffer returns to the
// pool when the last cv::Mat sharing it goes away. Thread-safe.
void create_pooled(cv::Mat& m, int rows, int cols, int type);

}  // namespace hdc::io::detail
