#include "engine/layout.h"

#include <algorithm>

#include "model/error.h"

namespace hdc::model {
namespace {

void require_map(const Tensor& x, const char* op) {
  if (x.rank() != 4 || x.dim(0) != 1)
    throw ModelError(std::string(op) + ": expected a (1, C, H, W) map, got " +
                     shape_string(x.shape()));
}

std::int64_t reflect_index(std::int64_t i, std::int64_t n) {
  if (i < 0) return -i;
  if (i >= n) return 2 * (n - 1) - i;
  return i;
}

}  // namespace

Tensor reflect_pad(const Tensor& x, std::int64_t p) {
  require_map(x, "reflect_pad");
  const std::int64_t h = x.height(), w = x.width();
  if (p >= h || p >= w)
    throw ModelError("reflect_pad: padding " + std::to_string(p) + " needs a map larger than " +
                     std::to_string(h) + "x" + std::to_string(w));
  Tensor out = Tensor::uninitialized_map(x.channels(), h + 2 * p, w + 2 * p);
  for (std::int64_t c = 0; c < x.channels(); ++c)
    for (std::int64_t y = 0; y < h + 2 * p; ++y) {
      const float* src = x.plane(c) + reflect_index(y - p, h) * w;
      float* dst = out.plane(c) + y * (w + 2 * p);
      for (std::int64_t xx = 0; xx < w + 2 * p; ++xx) dst[xx] = src[reflect_index(xx - p, w)];
    }
  return out;
}

Tensor zero_pad_to(const Tensor& x, std::int64_t h, std::int64_t w) {
  require_map(x, "zero_pad_to");
  if (h == x.height() && w == x.width()) return x;
  Tensor out = Tensor::map(x.channels(), h, w);
  const std::int64_t ch = std::min(h, x.height()), cw = std::min(w, x.width());
  for (std::int64_t c = 0; c < x.channels(); ++c)
    for (std::int64_t y = 0; y < ch; ++y)
      std::copy_n(x.plane(c) + y * x.width(), cw, out.plane(c) + y * w);
  return out;
}

Tensor crop(Tensor x, std::int64_t h, std::int64_t w) {
  require_map(x, "crop");
  if (h > x.height() || w > x.width())
    throw ModelError("crop: " + std::to_string(h) + "x" + std::to_string(w) + " is larger than " +
                     shape_string(x.shape()));
  if (h == x.height() && w == x.width()) return x;
  return zero_pad_to(x, h, w);
}

Tensor concat_channels(const std::vector<const Tensor*>& parts) {
  std::int64_t c = 0;
  for (const Tensor* p : parts) {
    require_map(*p, "concat_channels");
    if (p->height() != parts[0]->height() || p->width() != parts[0]->width())
      throw ModelError("concat_channels: " + shape_string(p->shape()) + " does not match " +
                       shape_string(parts[0]->shape()));
    c += p->channels();
  }
  Tensor out = Tensor::uninitialized_map(c, parts[0]->height(), parts[0]->width());
  float* dst = out.data();
  for (const Tensor* p : parts) dst = std::copy(p->data(), p->data() + p->size(), dst);
  return out;
}

Tensor interleave_channels(const Tensor& a, const Tensor& b) {
  if (a.shape() != b.shape())
    throw ModelError("interleave_channels: " + shape_string(a.shape()) + " vs " +
                     shape_string(b.shape()));
  const std::int64_t hw = a.height() * a.width();
  Tensor out = Tensor::uninitialized_map(2 * a.channels(), a.height(), a.width());
  for (std::int64_t c = 0; c < a.channels(); ++c) {
    std::copy_n(a.plane(c), hw, out.plane(2 * c));
    std::copy_n(b.plane(c), hw, out.plane(2 * c + 1));
  }
  return out;
}

Tensor repeat_channels(const Tensor& x, std::int64_t times) {
  Tensor out = Tensor::uninitialized_map(x.channels() * times, x.height(), x.width());
  for (std::int64_t t = 0; t < times; ++t)
    std::copy(x.data(), x.data() + x.size(), out.data() + t * x.size());
  return out;
}

Tensor pixel_shuffle(const Tensor& x, std::int64_t r) {
  require_map(x, "pixel_shuffle");
  if (x.channels() % (r * r))
    throw ModelError("pixel_shuffle: " + std::to_string(x.channels()) +
                     " channels not divisible by " + std::to_string(r * r));
  const std::int64_t c = x.channels() / (r * r), h = x.height(), w = x.width();
  Tensor out = Tensor::uninitialized_map(c, h * r, w * r);
  for (std::int64_t o = 0; o < c; ++o)
    for (std::int64_t dy = 0; dy < r; ++dy)
      for (std::int64_t dx = 0; dx < r; ++dx) {
        const float* src = x.plane(o * r * r + dy * r + dx);
        for (std::int64_t y = 0; y < h; ++y)
          for (std::int64_t xx = 0; xx < w; ++xx)
            out.at(o, y * r + dy, xx * r + dx) = src[y * w + xx];
      }
  return out;
}

Tensor add(const Tensor& a, const Tensor& b) {
  Tensor out = a;
  add_in_place(out, b);
  return out;
}

void add_in_place(Tensor& a, const Tensor& b) {
  if (a.shape() != b.shape())
    throw ModelError("add: " + shape_string(a.shape()) + " vs " + shape_string(b.shape()));
  for (std::int64_t i = 0; i < a.size(); ++i) a[i] += b[i];
}

Matrix to_tokens(const Tensor& x) {
  require_map(x, "to_tokens");
  const std::int64_t c = x.channels(), hw = x.height() * x.width();
  Matrix m(hw, c);
  m.eigen() = ConstMatrixMap(x.data(), c, hw).transpose();
  return m;
}

Tensor from_tokens(const Matrix& tokens, std::int64_t h, std::int64_t w) {
  if (tokens.rows() != h * w)
    throw ModelError("from_tokens: " + std::to_string(tokens.rows()) + " tokens for a " +
                     std::to_string(h) + "x" + std::to_string(w) + " map");
  Tensor out = Tensor::uninitialized_map(tokens.cols(), h, w);
  MatrixMap(out.data(), tokens.cols(), h * w) = tokens.transpose();
  return out;
}

}  // namespace hdc::model
