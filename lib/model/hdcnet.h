// TDCNet and HDCNet: Swin RGB-D branch + ResNet depth branch fused per stage (plain addition,
// SMFM at stages 1-3 and/or BTMFM at stage 4 as the config says), TDCNet decoder and head.
// `tdcnet` is exactly this network with both fusion modules off.
#pragma once

#include <memory>
#include <optional>

#include "model/decoder.h"
#include "model/fusion.h"
#include "model/network.h"
#include "model/resnet.h"
#include "model/swin.h"

namespace hdc::model {

class HdcNet : public Network {
 public:
  // Builds the network from the config and tensors of `w` (arch "tdcnet" forces both modules off).
  HdcNet(WeightSource& w, bool is_tdcnet);
  Tensor forward(const Tensor& rgb, const Tensor& depth) const override;

 private:
  bool smfm_ = false, btmfm_ = false;
  std::unique_ptr<DepthResNet> resnet_;
  std::unique_ptr<SwinEncoder> encoder_;
  std::vector<Smfm> smfm_modules_;
  std::unique_ptr<Btmfm> btmfm_module_;
  std::unique_ptr<TdcDecoder> decoder_;
};

}  // namespace hdc::model
