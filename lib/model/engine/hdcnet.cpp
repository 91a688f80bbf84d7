#include "engine/hdcnet.h"

#include "engine/layout.h"
#include "model/error.h"

namespace hdc::model {
namespace {

std::string where(const WeightSource& w) { return "weights file '" + w.path().string() + "': "; }

void require_positive(const WeightSource& w, const std::string& field, std::int64_t value) {
  if (value < 1) throw ModelError(where(w) + "config field '" + field + "' must be >= 1");
}

}  // namespace

HdcNet::HdcNet(WeightSource& w, bool is_tdcnet) {
  SwinConfig swin;
  swin.in_chans = config_int(w, "in_chans");
  swin.patch_size = config_int(w, "patch_size");
  swin.embed_dim = config_int(w, "embed_dim");
  swin.window_size = config_int(w, "window_size");
  swin.mlp_ratio = config_int(w, "mlp_ratio");
  swin.depths = config_int_list(w, "depths");
  swin.num_heads = config_int_list(w, "num_heads");
  const std::vector<int> widths = config_int_list(w, "resnet_widths");
  const std::vector<int> blocks = config_int_list(w, "resnet_blocks");
  const std::int64_t decoder_width = config_int(w, "decoder_width");
  const std::int64_t head_width = config_int(w, "head_width");
  smfm_ = config_bool(w, "smfm");
  btmfm_ = config_bool(w, "btmfm");
  if (is_tdcnet && (smfm_ || btmfm_))
    throw ModelError(where(w) + "arch 'tdcnet' needs config fields 'smfm' and 'btmfm' false");
  for (const char* f : {"in_chans", "patch_size", "embed_dim", "window_size", "mlp_ratio"})
    require_positive(w, f, config_int(w, f));
  if (swin.in_chans != 4)
    throw ModelError(where(w) + "config field 'in_chans' must be 4 (RGB + depth)");
  if (swin.depths.size() != 4 || swin.num_heads.size() != 4)
    throw ModelError(where(w) + "config fields 'depths' and 'num_heads' need 4 entries");
  std::vector<std::int64_t> dims;
  for (std::size_t i = 0; i < 4; ++i) {
    dims.push_back(swin.embed_dim << i);
    if (swin.num_heads[i] < 1 || dims[i] % swin.num_heads[i])
      throw ModelError(where(w) + "config field 'num_heads' entry " + std::to_string(i) +
                       " does not divide the stage width " + std::to_string(dims[i]));
    if (swin.depths[i] < 1)
      throw ModelError(where(w) + "config field 'depths' entries must be >= 1");
  }
  if (widths.size() != 4 || blocks.size() != 4)
    throw ModelError(where(w) + "config fields 'resnet_widths' and 'resnet_blocks' need 4 entries");
  for (std::size_t i = 0; i < 4; ++i)
    if (widths[i] != dims[i])
      throw ModelError(
          where(w) +
          "config field 'resnet_widths' must equal the Swin stage widths (embed_dim * 2^i)");
  if (dims[1] / 8 < 1)
    throw ModelError(where(w) +
                     "config field 'embed_dim' too small for the decoder's channel attention");

  resnet_ = std::make_unique<DepthResNet>(w, "resnet", widths, blocks);
  encoder_ = std::make_unique<SwinEncoder>(w, "encoder", swin);
  w.allow_unused("encoder.norm.");  // classification head of upstream's Swin, unused
  w.allow_unused("encoder.head.");
  if (smfm_ || btmfm_) {
    const std::int64_t reduction = config_int(w, "smfm_reduction");
    const std::int64_t branches = config_int(w, "smfm_branches");
    require_positive(w, "smfm_reduction", reduction);
    require_positive(w, "smfm_branches", branches);
    if (smfm_)
      for (int i = 0; i < 3; ++i)
        smfm_modules_.emplace_back(w, "smfm." + std::to_string(i),
                                   dims[static_cast<std::size_t>(i)], reduction, branches);
    if (btmfm_) {
      BtmfmConfig b;
      b.dim = dims[3];
      b.heads = config_int(w, "btmfm_heads");
      b.mlp_ratio = config_int(w, "btmfm_mlp_ratio");
      b.smfm_reduction = reduction;
      b.smfm_branches = branches;
      b.mamba = {dims[3], config_int(w, "mamba_d_state"), config_int(w, "mamba_d_conv"),
                 config_int(w, "mamba_expand"), config_int(w, "mamba_dt_rank")};
      b.mamba_residual = config_bool(w, "mamba_residual");
      for (const char* f : {"btmfm_heads", "btmfm_mlp_ratio", "mamba_d_state", "mamba_d_conv",
                            "mamba_expand", "mamba_dt_rank"})
        require_positive(w, f, config_int(w, f));
      if (b.dim % b.heads)
        throw ModelError(where(w) + "config field 'btmfm_heads' does not divide the stage-4 width");
      btmfm_module_ = std::make_unique<Btmfm>(w, "btmfm", b);
    }
  }
  decoder_ = std::make_unique<TdcDecoder>(w, dims, decoder_width, head_width);
}

Tensor HdcNet::forward(const Tensor& rgb, const Tensor& depth) const {
  std::vector<Tensor> fd = resnet_->forward(depth);
  std::vector<Tensor> fr = encoder_->forward(concat_channels({&rgb, &depth}));
  std::vector<Tensor> fused;
  for (std::size_t i = 0; i < 4; ++i) {
    if (fr[i].shape() != fd[i].shape())
      throw ModelError("hdcnet: stage " + std::to_string(i + 1) + " maps differ: " +
                       shape_string(fr[i].shape()) + " vs " + shape_string(fd[i].shape()));
    if (i < 3 && smfm_)
      fused.push_back(smfm_modules_[i].forward(fr[i], fd[i]));
    else if (i == 3 && btmfm_)
      fused.push_back(btmfm_module_->forward(fr[i], fd[i]));
    else
      fused.push_back(add(fr[i], fd[i]));
    fr[i] = Tensor();  // only the fused maps are needed from here on
    fd[i] = Tensor();
  }
  return decoder_->forward(fused, rgb.height(), rgb.width());
}

}  // namespace hdc::model
