#include "metrics/nearest_resize.h"

#include <cstdint>
#include <cstring>
#include <vector>

#include "metrics/error.h"

namespace hdc::metrics {

cv::Mat resize_nearest(const cv::Mat& src, int width, int height) {
  if (src.empty()) throw MetricsError("resize_nearest: empty image");
  if (width <= 0 || height <= 0) throw MetricsError("resize_nearest: non-positive target size");
  if (src.cols == width && src.rows == height) return src;
  const std::size_t elem = src.elemSize();
  std::vector<int> source_col(width);
  for (int x = 0; x < width; ++x) {
    source_col[x] = static_cast<int>(static_cast<std::int64_t>(x) * src.cols / width);
  }
  cv::Mat dst(height, width, src.type());
  for (int y = 0; y < height; ++y) {
    const int sy = static_cast<int>(static_cast<std::int64_t>(y) * src.rows / height);
    const std::uint8_t* in = src.ptr<std::uint8_t>(sy);
    std::uint8_t* out = dst.ptr<std::uint8_t>(y);
    switch (elem) {
      case 4:
        for (int x = 0; x < width; ++x) {
          std::memcpy(out + 4 * x, in + 4 * static_cast<std::size_t>(source_col[x]), 4);
        }
        break;
      case 1:
        for (int x = 0; x < width; ++x) out[x] = in[source_col[x]];
        break;
      default:
        for (int x = 0; x < width; ++x) {
          std::memcpy(out + elem * x, in + elem * static_cast<std::size_t>(source_col[x]), elem);
        }
    }
  }
  return dst;
}

}  // namespace hdc::metrics
