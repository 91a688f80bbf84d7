#include "engine/swin.h"

#include "engine/activations.h"
#include "engine/layout.h"
#include "engine/swin_window.h"
#include "model/error.h"

namespace hdc::model {

SwinBlock::SwinBlock(WeightSource& w, const std::string& p, std::int64_t dim, std::int64_t heads,
                     std::int64_t window, std::int64_t shift, std::int64_t mlp_ratio)
    : window_(window),
      shift_(shift),
      norm1_(LayerNorm::load(w, p + ".norm1", dim)),
      norm2_(LayerNorm::load(w, p + ".norm2", dim)),
      attn_(w, p + ".attn", dim, heads, window),
      fc1_(Linear::load(w, p + ".mlp.fc1", dim, dim * mlp_ratio, true)),
      fc2_(Linear::load(w, p + ".mlp.fc2", dim * mlp_ratio, dim, true)) {}

void SwinBlock::forward(Matrix& x, std::int64_t h, std::int64_t w) const {
  const std::int64_t c = x.cols();
  const Matrix normed = norm1_.forward(x);
  // Padded tokens are zeros after the norm, as F.pad does in the reference.
  const std::int64_t hp = (h + window_ - 1) / window_ * window_;
  const std::int64_t wp = (w + window_ - 1) / window_ * window_;
  const IndexBuffer pos = window_positions(hp, wp, window_, shift_);
  Matrix windows = Matrix::Zero(hp * wp, c);
  for (std::int64_t r = 0; r < hp * wp; ++r) {
    const std::int64_t y = pos[static_cast<std::size_t>(r)] / wp,
                       xx = pos[static_cast<std::size_t>(r)] % wp;
    if (y < h && xx < w) windows.row(r) = normed.row(y * w + xx);
  }
  const FloatBuffer mask =
      shift_ > 0 ? shifted_window_mask(hp, wp, window_, shift_) : FloatBuffer{};
  const Matrix attended = attn_.forward(windows, mask);
  for (std::int64_t r = 0; r < hp * wp; ++r) {
    const std::int64_t y = pos[static_cast<std::size_t>(r)] / wp,
                       xx = pos[static_cast<std::size_t>(r)] % wp;
    if (y < h && xx < w) x.row(y * w + xx) += attended.row(r);
  }
  // TDCNet's Swin uses ReLU in the MLP
  x += fc2_.forward(fc1_.forward(norm2_.forward(x), Activation::ReLU));
}

PatchMerging::PatchMerging(WeightSource& w, const std::string& p, std::int64_t dim)
    : norm_(LayerNorm::load(w, p + ".norm", 4 * dim)),
      reduction_(Linear::load(w, p + ".reduction", 4 * dim, 2 * dim, false)) {}

Matrix PatchMerging::gather(const Matrix& x, std::int64_t h, std::int64_t w) {
  const std::int64_t c = x.cols(), h2 = (h + 1) / 2, w2 = (w + 1) / 2;
  Matrix out = Matrix::Zero(h2 * w2, 4 * c);
  const std::int64_t dy[4] = {0, 1, 0, 1}, dx[4] = {0, 0, 1, 1};
  for (std::int64_t y = 0; y < h2; ++y)
    for (std::int64_t xx = 0; xx < w2; ++xx)
      for (int q = 0; q < 4; ++q) {
        const std::int64_t sy = 2 * y + dy[q], sx = 2 * xx + dx[q];
        if (sy < h && sx < w) out.block(y * w2 + xx, q * c, 1, c) = x.row(sy * w + sx);
      }
  return out;
}

Matrix PatchMerging::forward(const Matrix& x, std::int64_t& h, std::int64_t& w) const {
  Matrix merged = gather(x, h, w);
  h = (h + 1) / 2;
  w = (w + 1) / 2;
  norm_.apply_in_place(merged);
  return reduction_.forward(merged);
}

SwinEncoder::SwinEncoder(WeightSource& w, const std::string& p, const SwinConfig& cfg)
    : config_(cfg) {
  patch_proj_ = Conv2d::load(
      w, p + ".patch_embed.proj",
      {cfg.in_chans, cfg.embed_dim, cfg.patch_size, cfg.patch_size, 0, 1, PadMode::Zeros, true});
  patch_norm_ = LayerNorm::load(w, p + ".patch_embed.norm", cfg.embed_dim);
  for (std::size_t s = 0; s < cfg.depths.size(); ++s) {
    const std::int64_t dim = cfg.embed_dim << s;
    const std::string layer = p + ".layers." + std::to_string(s);
    if (s > 0) merges_.emplace_back(w, layer + ".downsample", dim / 2);
    std::vector<SwinBlock> blocks;
    for (int b = 0; b < cfg.depths[s]; ++b)
      blocks.emplace_back(w, layer + ".blocks." + std::to_string(b), dim, cfg.num_heads[s],
                          cfg.window_size, b % 2 ? cfg.window_size / 2 : 0, cfg.mlp_ratio);
    stages_.push_back(std::move(blocks));
  }
}

std::vector<Tensor> SwinEncoder::forward(const Tensor& input) const {
  const std::int64_t ps = config_.patch_size;
  const Tensor padded =
      zero_pad_to(input, (input.height() + ps - 1) / ps * ps, (input.width() + ps - 1) / ps * ps);
  const Tensor embedded = patch_proj_.forward(padded);
  std::int64_t h = embedded.height(), w = embedded.width();
  Matrix x = to_tokens(embedded);
  patch_norm_.apply_in_place(x);
  std::vector<Tensor> outputs;
  for (std::size_t s = 0; s < stages_.size(); ++s) {
    if (s > 0) x = merges_[s - 1].forward(x, h, w);
    for (const SwinBlock& block : stages_[s]) block.forward(x, h, w);
    outputs.push_back(from_tokens(x, h, w));
  }
  return outputs;
}

}  // namespace hdc::model
