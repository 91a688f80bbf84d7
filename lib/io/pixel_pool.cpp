#include "io/pixel_pool.h"

#include <cstddef>
#include <mutex>
#include <unordered_map>
#include <vector>

namespace hdc::io::detail {
namespace {

// Idle buffers kept at most (several frames' worth of 1280x720 depth maps, per thread in flight).
constexpr std::size_t kMaxIdleBytes = std::size_t{96} << 20;

// cv::MatAllocator as OpenCV's standard one (cv::fastMalloc / cv::fastFree), except that freed
// buffers are parked by size for reuse.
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
    if (!data) data = take(total);
    if (!data) data = static_cast<uchar*>(cv::fastMalloc(total));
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
    if (!(u->flags & cv::UMatData::USER_ALLOCATED) && u->origdata) give_back(u->origdata, u->size);
    u->origdata = nullptr;
    delete u;
  }

 private:
  uchar* take(std::size_t size) const {
    std::lock_guard<std::mutex> lock(mutex_);
    const auto it = idle_.find(size);
    if (it == idle_.end() || it->second.empty()) return nullptr;
    uchar* data = it->second.back();
    it->second.pop_back();
    idle_bytes_ -= size;
    return data;
  }

  void give_back(uchar* data, std::size_t size) const {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (idle_bytes_ + size <= kMaxIdleBytes) {
        idle_[size].push_back(data);
        idle_bytes_ += size;
        return;
      }
    }
    cv::fastFree(data);
  }

  mutable std::mutex mutex_;
  mutable std::unordered_map<std::size_t, std::vector<uchar*>> idle_;
  mutable std::size_t idle_bytes_ = 0;
};

// Never destroyed: images may outlive every static object (their buffers stay reachable).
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
