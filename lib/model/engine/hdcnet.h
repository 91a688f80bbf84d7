// TDCNet and HDCNet: Swin RGB-D branch + ResNet depth branch fused per stage (plain addition,
// SMFM at stages 1-3 and/or BTMFM at stage 4 as the config says), TDCNet decoder and head.
// `tdcnet` is exactly this network with both fusion modules off.
#pragma once

#include <memory>
#include <optional>

#include "engine/decoder.h"
#include "engine/fusion.h"
#include "engine/network.h"
#include "engine/resnet.h"
#include "engine/swin.h"

namespace hdc::model {

class HdcNet : public Network {
 public:
  // Builds the network from the config and tensors of `w` (arch "tdcnet" forces both modules off).
  HdcNet(WeightSource& w, bool is_tdcnet);
  Tensor forward(const Tensor& rgb, const Tensor& depth) const override;
  // The decoder's MFFM at the smallest scale reflect-pads its map by 3 for a 7x7 convolution:
  // that map, 1/16 of the input rounded up, needs at least 4x4.
  std::int64_t min_input_size() const override { return 49; }
  const char* min_input_reason() const override {
    return "its smallest feature map, 1/16 of the input, must be at least 4x4";
  }

 private:
  bool smfm_ = false, btmfm_ = false;
  std::unique_ptr<DepthResNet> resnet_;
  std::unique_ptr<SwinEncoder> encoder_;
  std::vector<Smfm> smfm_modules_;
  std::unique_ptr<Btmfm> btmfm_module_;
  std::unique_ptr<TdcDecoder> decoder_;
};

}  // namespace hdc::model
