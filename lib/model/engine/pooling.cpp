#include "engine/pooling.h"

#include <algorithm>
#include <limits>

#include "model/error.h"

namespace hdc::model {

Tensor adaptive_avg_pool(const Tensor& x, std::int64_t oh, std::int64_t ow) {
  const std::int64_t h = x.height(), w = x.width();
  if (oh <= 0 || ow <= 0) throw ModelError("adaptive_avg_pool: output size must be positive");
  Tensor out = Tensor::map(x.channels(), oh, ow);
  for (std::int64_t c = 0; c < x.channels(); ++c)
    for (std::int64_t i = 0; i < oh; ++i) {
      const std::int64_t y0 = (i * h) / oh, y1 = ((i + 1) * h + oh - 1) / oh;
      for (std::int64_t j = 0; j < ow; ++j) {
        const std::int64_t x0 = (j * w) / ow, x1 = ((j + 1) * w + ow - 1) / ow;
        float sum = 0.0f;
        for (std::int64_t y = y0; y < y1; ++y)
          for (std::int64_t xx = x0; xx < x1; ++xx) sum += x.at(c, y, xx);
        out.at(c, i, j) = sum / static_cast<float>((y1 - y0) * (x1 - x0));
      }
    }
  return out;
}

Tensor avg_pool(const Tensor& x, std::int64_t k) {
  const std::int64_t oh = x.height() / k, ow = x.width() / k;
  Tensor out = Tensor::map(x.channels(), oh, ow);
  for (std::int64_t c = 0; c < x.channels(); ++c)
    for (std::int64_t i = 0; i < oh; ++i)
      for (std::int64_t j = 0; j < ow; ++j) {
        float sum = 0.0f;
        for (std::int64_t dy = 0; dy < k; ++dy)
          for (std::int64_t dx = 0; dx < k; ++dx) sum += x.at(c, i * k + dy, j * k + dx);
        out.at(c, i, j) = sum / static_cast<float>(k * k);
      }
  return out;
}

Tensor max_pool(const Tensor& x, std::int64_t k, std::int64_t stride, std::int64_t padding) {
  const std::int64_t h = x.height(), w = x.width();
  const std::int64_t oh = (h + 2 * padding - k) / stride + 1,
                     ow = (w + 2 * padding - k) / stride + 1;
  Tensor out = Tensor::map(x.channels(), oh, ow);
  for (std::int64_t c = 0; c < x.channels(); ++c)
    for (std::int64_t i = 0; i < oh; ++i)
      for (std::int64_t j = 0; j < ow; ++j) {
        float best = -std::numeric_limits<float>::infinity();
        for (std::int64_t dy = 0; dy < k; ++dy)
          for (std::int64_t dx = 0; dx < k; ++dx) {
            const std::int64_t y = i * stride - padding + dy, xx = j * stride - padding + dx;
            if (y >= 0 && y < h && xx >= 0 && xx < w) best = std::max(best, x.at(c, y, xx));
          }
        out.at(c, i, j) = best;
      }
  return out;
}

std::vector<float> global_avg_pool(const Tensor& x) {
  const std::int64_t hw = x.height() * x.width();
  std::vector<float> out(static_cast<std::size_t>(x.channels()));
  for (std::int64_t c = 0; c < x.channels(); ++c) {
    double sum = 0.0;
    const float* p = x.plane(c);
    for (std::int64_t i = 0; i < hw; ++i) sum += p[i];
    out[static_cast<std::size_t>(c)] = static_cast<float>(sum / static_cast<double>(hw));
  }
  return out;
}

Tensor channel_mean(const Tensor& x) {
  const std::int64_t hw = x.height() * x.width();
  Tensor out = Tensor::map(1, x.height(), x.width());
  for (std::int64_t c = 0; c < x.channels(); ++c) {
    const float* p = x.plane(c);
    for (std::int64_t i = 0; i < hw; ++i) out[i] += p[i];
  }
  for (std::int64_t i = 0; i < hw; ++i) out[i] /= static_cast<float>(x.channels());
  return out;
}

Tensor channel_max(const Tensor& x) {
  const std::int64_t hw = x.height() * x.width();
  Tensor out = Tensor::map(1, x.height(), x.width());
  std::copy_n(x.plane(0), hw, out.data());
  for (std::int64_t c = 1; c < x.channels(); ++c) {
    const float* p = x.plane(c);
    for (std::int64_t i = 0; i < hw; ++i) out[i] = std::max(out[i], p[i]);
  }
  return out;
}

}  // namespace hdc::model
