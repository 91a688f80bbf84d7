#include "io/pixel_pool.h"

#include <cstddef>

#include "core/buffer_pool.h"

namespace hdc::io::detail {
namespace {

// Idle buffers kept at most (several frames' worth of 1280x720 depth maps, per thread in flight).
constexpr std::size_t kMaxIdleBytes = std::size_t{96} << 20;

// Never destroyed: images may outlive every static object (their buffers stay reachable).
BufferPool& buffers() {
  static BufferPool* const pool = new BufferPool({.max_idle_bytes = kMaxIdleBytes,
                                                  .min_pooled_bytes = 0,
                                                  .bound_by_high_water = false,
                                                  .huge_pages = false});
  return *pool;
}

// cv::MatAllocator as OpenCV's standard one, except that the pixels come from (and go back to)
// the pool, which hands freed buffers to the next image of the same byte size.
class PoolAllocator final : public cv::MatAllocator {
 public:
  cv::UMatData* allocate(int dims, const int* sizes, int type, void* data0, size_t* step,
                         cv::AccessFlag, cv::UMatUsageFlags) const override {
    std::size_t total = CV_ELEM_SIZE(type);
    for (int i = dims - 1; i >= 0; --i) {
      if (step) {
        if (data0 && step[i] != cv::Mat::AUTO_STEP)
          total = step[i];
        else
          step[i] = total;
      }
      total *= static_cast<std::size_t>(sizes[i]);
    }
    uchar* data = static_cast<uchar*>(data0);
    if (!data) data = static_cast<uchar*>(buffers().acquire(total));
    auto* u = new cv::UMatData(this);
    u->data = u->origdata = data;
    u->size = total;
    if (data0) u->flags |= cv::UMatData::USER_ALLOCATED;
    return u;
  }

  bool allocate(cv::UMatData* u, cv::AccessFlag, cv::UMatUsageFlags) const override {
    return u != nullptr;
  }

  void deallocate(cv::UMatData* u) const override {
    if (!u) return;
    CV_Assert(u->urefcount == 0 && u->refcount == 0);
    if (!(u->flags & cv::UMatData::USER_ALLOCATED) && u->origdata)
      buffers().release(u->origdata, u->size);
    u->origdata = nullptr;
    delete u;
  }
};

const PoolAllocator& pool() {
  static const PoolAllocator* const instance = new PoolAllocator;
  return *instance;
}

}  // namespace

void create_pooled(cv::Mat& m, int rows, int cols, int type) {
  m.release();
  m.allocator = const_cast<PoolAllocator*>(&pool());
  m.create(rows, cols, type);
}

}  // namespace hdc::io::detail
