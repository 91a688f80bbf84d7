#include "model/model.h"

#include <omp.h>
#include <cmath>

#include "model/dfnet.h"
#include "model/hdcnet.h"
#include "model/onednn.h"
#include "model/parallel.h"
#include "model/pass_memory.h"
#include "model/weight_source.h"

namespace hdc::model {

Model::~Model() = default;
Model::Model(Model&&) noexcept = default;
Model& Model::operator=(Model&&) noexcept = default;

Model Model::load(const std::filesystem::path& weights) {
  WeightsFile file = read_weights_file(weights);
  Model m;
  m.plans_ = std::make_unique<MemoryPlans>();
  m.path_ = weights;
  m.arch_ = file.arch;
  m.config_ = file.config;
  WeightSource source(std::move(file));
  if (m.arch_ == "tdcnet" || m.arch_ == "hdcnet")
    m.network_ = std::make_unique<HdcNet>(source, m.arch_ == "tdcnet");
  else if (m.arch_ == "dfnet")
    m.network_ = std::make_unique<DfNet>(source);
  else
    throw ModelError("weights file '" + weights.string() + "': unknown arch '" + m.arch_ +
                     "' (expected tdcnet, hdcnet or dfnet)");
  source.finish();
  return m;
}

void Model::set_precision(Precision p) {
  if (p == Precision::BF16 && !bf16_supported())
    throw ModelError("precision bf16: this CPU has no native bf16 arithmetic (AVX512-BF16 or AMX)");
  precision_ = p;
}

MemoryPlanStats Model::memory_stats() const { return plans_->stats(); }

Tensor Model::forward(const Tensor& rgb, const Tensor& depth) const {
  return forward(rgb, depth, nullptr);
}

Tensor Model::forward(const Tensor& rgb_in, const Tensor& depth_in, ForwardStats* stats) const {
  const auto& rs = rgb_in.shape();
  const bool rgb_ok =
      (rs.size() == 4 && rs[0] == 1 && rs[1] == 3) || (rs.size() == 3 && rs[0] == 3);
  if (!rgb_ok)
    throw ModelError("rgb input has shape " + shape_string(rs) +
                     ", expected (1, 3, H, W) or (3, H, W)");
  const std::int64_t h = rs[rs.size() - 2], w = rs[rs.size() - 1];
  const auto& ds = depth_in.shape();
  const bool depth_ok = (ds.size() == 2 || (ds.size() == 3 && ds[0] == 1) ||
                         (ds.size() == 4 && ds[0] == 1 && ds[1] == 1)) &&
                        ds[ds.size() - 2] == h && ds[ds.size() - 1] == w;
  if (!depth_ok)
    throw ModelError("depth input has shape " + shape_string(ds) + ", expected (1, " +
                     std::to_string(h) + ", " + std::to_string(w) + ") to match rgb");
  Tensor rgb = rgb_in.reshaped({1, 3, h, w});
  for (std::int64_t i = 0; i < rgb.size(); ++i)
    if (!std::isfinite(rgb[i])) throw ModelError("rgb input holds a non-finite value (NaN or inf)");
  Tensor depth = depth_in.reshaped({1, 1, h, w});
  for (std::int64_t i = 0; i < depth.size(); ++i)
    if (!std::isfinite(depth[i])) depth[i] = 0.0f;  // NaN/inf = no depth, like 0
  Tensor out;
  run_with_threads(threads_, [&] {
    const ForwardStatsScope scope(stats);
    const PrecisionScope precision(precision_);
    if (!plan_memory_) {
      out = network_->forward(rgb, depth);
      return;
    }
    const MemoryPlans::Key key{h, w, omp_get_max_threads(), static_cast<std::int64_t>(precision_)};
    out = plans_->run<Tensor>(key, [&] { return network_->forward(rgb, depth); });
  });
  return out.reshaped({1, h, w});
}

}  // namespace hdc::model
