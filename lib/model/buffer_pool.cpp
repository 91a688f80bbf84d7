#include "model/buffer_pool.h"

namespace hdc::model {

BufferPool& buffer_pool() {
  // Never destroyed: tensors in static storage may outlive any destruction order.
  static BufferPool* const pool = new BufferPool({.max_idle_bytes = 32u << 20,
                                                  .min_pooled_bytes = 64u << 10,
                                                  .bound_by_high_water = true,
                                                  .huge_pages = true});
  return *pool;
}

}  // namespace hdc::model
