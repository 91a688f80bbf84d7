#include "model/conv.h"

#include <algorithm>

#include "model/error.h"
#include "model/layout.h"
#include "model/matrix.h"
#include "model/parallel.h"

namespace hdc::model {
namespace {

using Strided = Eigen::Map<Matrix, 0, Eigen::OuterStride<>>;

// Columns of the im2col matrix per task: about 1 MB of patches per piece of work.
std::int64_t columns_per_task(std::int64_t k, std::int64_t n) {
  return std::clamp<std::int64_t>((256 * 1024) / std::max<std::int64_t>(k, 1), 32,
                                  std::max<std::int64_t>(n, 1));
}

}  // namespace

Conv2d::Conv2d(ConvSpec spec, Tensor weight, std::vector<float> bias)
    : spec_(spec), weight_(std::move(weight)), bias_(std::move(bias)) {
  if (spec_.groups < 1 || spec_.in % spec_.groups || spec_.out % spec_.groups)
    throw ModelError("conv2d: channels " + std::to_string(spec_.in) + "->" +
                     std::to_string(spec_.out) + " do not split into " +
                     std::to_string(spec_.groups) + " groups");
  std::vector<std::int64_t> expected{spec_.out, spec_.in / spec_.groups, spec_.kernel,
                                     spec_.kernel};
  if (weight_.shape() != expected)
    throw ModelError("conv2d: weight has shape " + shape_string(weight_.shape()) + ", expected " +
                     shape_string(expected));
  if (bias_.empty()) bias_.assign(static_cast<std::size_t>(spec_.out), 0.0f);
  if (static_cast<std::int64_t>(bias_.size()) != spec_.out)
    throw ModelError("conv2d: bias has " + std::to_string(bias_.size()) + " values, expected " +
                     std::to_string(spec_.out));
}

Conv2d Conv2d::load(WeightSource& w, const std::string& prefix, ConvSpec spec) {
  Tensor weight = w.take(
      prefix + ".weight",
      {spec.out, spec.in / std::max<std::int64_t>(spec.groups, 1), spec.kernel, spec.kernel});
  std::vector<float> bias;
  if (spec.bias) bias = w.take(prefix + ".bias", {spec.out}).values();
  return Conv2d(spec, std::move(weight), std::move(bias));
}

void Conv2d::fold(const BatchNorm& bn) {
  std::int64_t per_out = weight_.size() / spec_.out;
  for (std::int64_t o = 0; o < spec_.out; ++o) {
    float s = bn.scale[static_cast<std::size_t>(o)];
    for (std::int64_t i = 0; i < per_out; ++i) weight_[o * per_out + i] *= s;
    bias_[static_cast<std::size_t>(o)] =
        bias_[static_cast<std::size_t>(o)] * s + bn.shift[static_cast<std::size_t>(o)];
  }
}

Tensor Conv2d::forward(const Tensor& input) const {
  if (input.rank() != 4 || input.dim(0) != 1 || input.channels() != spec_.in)
    throw ModelError("conv2d: input " + shape_string(input.shape()) + " does not have " +
                     std::to_string(spec_.in) + " channels");
  const Tensor* xp = &input;
  Tensor padded;
  std::int64_t pad = spec_.padding;
  if (spec_.pad_mode == PadMode::Reflect && pad > 0) {
    padded = reflect_pad(input, pad);
    xp = &padded;
    pad = 0;
  }
  const Tensor& x = *xp;
  const std::int64_t h = x.height(), w = x.width(), k = spec_.kernel, s = spec_.stride;
  const std::int64_t ho = (h + 2 * pad - k) / s + 1, wo = (w + 2 * pad - k) / s + 1;
  if (ho <= 0 || wo <= 0)
    throw ModelError("conv2d: input " + shape_string(input.shape()) + " is smaller than the " +
                     std::to_string(k) + "x" + std::to_string(k) + " kernel");
  Tensor out = Tensor::map(spec_.out, ho, wo);
  const std::int64_t g_in = spec_.in / spec_.groups, g_out = spec_.out / spec_.groups;
  const std::int64_t kk = g_in * k * k, n = ho * wo;
  const bool pointwise = (k == 1 && s == 1 && pad == 0);
  const std::int64_t cols = columns_per_task(kk, n);
  const std::int64_t chunks = (n + cols - 1) / cols;

  parallel_for(spec_.groups * chunks, 1, [&](std::int64_t begin, std::int64_t end) {
    std::vector<float> patches;
    for (std::int64_t task = begin; task < end; ++task) {
      const std::int64_t g = task / chunks, p0 = (task % chunks) * cols;
      const std::int64_t m = std::min(cols, n - p0);
      ConstMatrixMap weight(weight_.data() + g * g_out * kk, g_out, kk);
      Strided result(out.plane(g * g_out) + p0, g_out, m, Eigen::OuterStride<>(n));
      if (pointwise) {
        Eigen::Map<const Matrix, 0, Eigen::OuterStride<>> src(x.plane(g * g_in) + p0, g_in, m,
                                                              Eigen::OuterStride<>(n));
        result.noalias() = weight * src;
      } else {
        patches.resize(static_cast<std::size_t>(kk * m));
        float* row = patches.data();
        for (std::int64_t c = 0; c < g_in; ++c) {
          const float* plane = x.plane(g * g_in + c);
          for (std::int64_t ky = 0; ky < k; ++ky)
            for (std::int64_t kx = 0; kx < k; ++kx, row += m) {
              // Output columns whose input column ox * s - pad + kx lies inside the map.
              const std::int64_t lo = std::clamp<std::int64_t>((pad - kx + s - 1) / s, 0, wo);
              const std::int64_t last = w - 1 + pad - kx;  // floor(last / s) + 1 columns, if any
              const std::int64_t hi = std::clamp<std::int64_t>(last < 0 ? 0 : last / s + 1, lo, wo);
              std::int64_t j = 0;
              for (std::int64_t p = p0; p < p0 + m;) {
                const std::int64_t oy = p / wo, ox0 = p % wo;
                const std::int64_t ox1 = std::min(wo, ox0 + (p0 + m - p));
                const std::int64_t iy = oy * s - pad + ky;
                float* dst = row + j;
                if (iy < 0 || iy >= h) {
                  std::fill(dst, dst + (ox1 - ox0), 0.0f);
                } else {
                  const std::int64_t base = iy * w - pad + kx;
                  for (std::int64_t ox = ox0; ox < ox1; ++ox)
                    dst[ox - ox0] = (ox >= lo && ox < hi) ? plane[base + ox * s] : 0.0f;
                }
                j += ox1 - ox0;
                p += ox1 - ox0;
              }
            }
        }
        ConstMatrixMap cols_matrix(patches.data(), kk, m);
        result.noalias() = weight * cols_matrix;
      }
      for (std::int64_t o = 0; o < g_out; ++o)
        result.row(o).array() += bias_[static_cast<std::size_t>(g * g_out + o)];
    }
  });
  return out;
}

ConvTranspose2d::ConvTranspose2d(std::int64_t kernel, Tensor weight, std::vector<float> bias)
    : kernel_(kernel), bias_(std::move(bias)) {
  if (weight.rank() != 4 || weight.dim(2) != kernel || weight.dim(3) != kernel)
    throw ModelError("conv_transpose2d: weight has shape " + shape_string(weight.shape()));
  in_ = weight.dim(0);
  out_ = weight.dim(1);
  if (bias_.empty()) bias_.assign(static_cast<std::size_t>(out_), 0.0f);
  const std::int64_t taps = kernel * kernel;
  rows_ = Tensor({out_ * taps, in_});
  for (std::int64_t i = 0; i < in_; ++i)
    for (std::int64_t o = 0; o < out_; ++o)
      for (std::int64_t t = 0; t < taps; ++t)
        rows_[(o * taps + t) * in_ + i] = weight[(i * out_ + o) * taps + t];
}

ConvTranspose2d ConvTranspose2d::load(WeightSource& w, const std::string& prefix, std::int64_t in,
                                      std::int64_t out, std::int64_t kernel) {
  Tensor weight = w.take(prefix + ".weight", {in, out, kernel, kernel});
  std::vector<float> bias = w.take(prefix + ".bias", {out}).values();
  return ConvTranspose2d(kernel, std::move(weight), std::move(bias));
}

void ConvTranspose2d::fold(const BatchNorm& bn) {
  const std::int64_t taps = kernel_ * kernel_;
  for (std::int64_t o = 0; o < out_; ++o) {
    const float s = bn.scale[static_cast<std::size_t>(o)];
    for (std::int64_t j = 0; j < taps * in_; ++j) rows_[o * taps * in_ + j] *= s;
    bias_[static_cast<std::size_t>(o)] =
        bias_[static_cast<std::size_t>(o)] * s + bn.shift[static_cast<std::size_t>(o)];
  }
}

Tensor ConvTranspose2d::forward(const Tensor& x) const {
  if (x.rank() != 4 || x.channels() != in_)
    throw ModelError("conv_transpose2d: input " + shape_string(x.shape()) + " does not have " +
                     std::to_string(in_) + " channels");
  const std::int64_t h = x.height(), w = x.width(), n = h * w, k = kernel_, taps = k * k;
  Tensor out = Tensor::map(out_, h * k, w * k);
  const std::int64_t cols = columns_per_task(in_, n);
  const std::int64_t chunks = (n + cols - 1) / cols;
  parallel_for(chunks, 1, [&](std::int64_t begin, std::int64_t end) {
    Matrix y;
    for (std::int64_t task = begin; task < end; ++task) {
      const std::int64_t p0 = task * cols, m = std::min(cols, n - p0);
      Eigen::Map<const Matrix, 0, Eigen::OuterStride<>> src(x.data() + p0, in_, m,
                                                            Eigen::OuterStride<>(n));
      ConstMatrixMap weight(rows_.data(), out_ * taps, in_);
      y.noalias() = weight * src;
      for (std::int64_t o = 0; o < out_; ++o) {
        float* dst = out.plane(o);
        const float b = bias_[static_cast<std::size_t>(o)];
        for (std::int64_t t = 0; t < taps; ++t) {
          const std::int64_t dy = t / k, dx = t % k;
          const float* row = y.data() + (o * taps + t) * m;
          for (std::int64_t j = 0; j < m; ++j) {
            const std::int64_t p = p0 + j, iy = p / w, ix = p % w;
            dst[(iy * k + dy) * (w * k) + ix * k + dx] = row[j] + b;
          }
        }
      }
    }
  });
  return out;
}

}  // namespace hdc::model
