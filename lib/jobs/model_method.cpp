#include "jobs/model_method.h"

#include <openssl/evp.h>

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <future>
#include <thread>
#include <vector>

#include "core/home_thread.h"
#include "io/error.h"
#include "jobs/model_tensor.h"
#include "metrics/model_input.h"
#include "model/model.h"

namespace hdc::jobs {
namespace {

class ModelPredictor final : public runs::Predictor {
 public:
  ModelPredictor(std::string name, std::shared_ptr<model::Model> model,
                 const metrics::Protocol& protocol, int threads)
      : name_(std::move(name)), model_(std::move(model)), protocol_(protocol) {
    // Never 0 inside the pipeline: the runner would then run in the pipeline's own arena and
    // could pick up another frame's work while waiting (see predict()).
    const int cores = static_cast<int>(std::thread::hardware_concurrency());
    model_->set_threads(threads > 0 ? threads : (cores > 0 ? cores : 1));
    // Compiling the kernels, transforming the weights and planning the memory for the input
    // size happen once, on the home thread, while the caller goes on (opening the dataset,
    // reading earlier results) instead of inside the first frame (wait_until_ready()).
    prepared_ = home_
                    .post([this] {
                      model_->prepare(protocol_.model_input_height, protocol_.model_input_width);
                    })
                    .share();
  }

  const std::string& name() const override { return name_; }
  std::string kind() const override { return "model"; }
  std::string source() const override {
    return std::filesystem::absolute(model_->path()).lexically_normal().string();
  }
  bool needs_rgb() const override { return true; }

  void wait_until_ready() const override { std::shared_future<void>(prepared_).get(); }

  // The preparation runs on the home thread before any pass handed over later, so predict()
  // need not wait for it (were it to fail, the same pass at the same size fails there too).
  cv::Mat predict(const io::Frame& frame, const metrics::ScoringReference&) const override {
    const ModelTensors input = model_tensors(metrics::model_input(frame, protocol_));
    // One frame at a time, always on the same thread (core/home_thread.h says why): the runner
    // uses every thread it was given. The calling pipeline thread blocks meanwhile instead of
    // taking another frame, which would only wait for the same thread.
    const model::Tensor out = home_.run([&] { return model_->forward(input.rgb, input.depth); });
    return prediction_image(out);
  }

 private:
  std::string name_;
  // Shared with later predictors of the same weights (EvaluationMethods::set_protocol), which
  // replace this one: never two at a time.
  std::shared_ptr<model::Model> model_;
  metrics::Protocol protocol_;
  mutable core::HomeThread home_;
  std::shared_future<void> prepared_;  // after home_: destroyed first, never waited on there
};

}  // namespace

std::string file_sha256(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw io::IoError(file.string(), "cannot open");
  std::unique_ptr<EVP_MD_CTX, decltype(&EVP_MD_CTX_free)> ctx(EVP_MD_CTX_new(), EVP_MD_CTX_free);
  if (!ctx || EVP_DigestInit_ex(ctx.get(), EVP_sha256(), nullptr) != 1)
    throw io::IoError(file.string(), "cannot start SHA-256");
  std::vector<char> buffer(1 << 16);
  while (in) {
    in.read(buffer.data(), static_cast<std::streamsize>(buffer.size()));
    if (in.gcount() > 0)
      EVP_DigestUpdate(ctx.get(), buffer.data(), static_cast<std::size_t>(in.gcount()));
  }
  if (in.bad()) throw io::IoError(file.string(), "read failed");
  unsigned char digest[EVP_MAX_MD_SIZE];
  unsigned int length = 0;
  EVP_DigestFinal_ex(ctx.get(), digest, &length);
  std::string hex;
  char byte[3];
  for (unsigned int i = 0; i < length; ++i) {
    std::snprintf(byte, sizeof byte, "%02x", digest[i]);
    hex += byte;
  }
  return hex;
}

LoadedWeights load_method_weights(const std::filesystem::path& weights,
                                  model::Precision precision) {
  auto m = std::make_shared<model::Model>(model::Model::load(weights));
  m->set_precision(precision);
  LoadedWeights loaded;
  loaded.provenance.file = std::filesystem::absolute(weights).lexically_normal().string();
  loaded.provenance.sha256 = file_sha256(weights);
  loaded.provenance.arch = m->arch();
  loaded.provenance.smfm = m->config().value("smfm", false);
  loaded.provenance.btmfm = m->config().value("btmfm", false);
  loaded.provenance.precision = model::precision_name(precision);
  loaded.model = std::move(m);
  return loaded;
}

std::unique_ptr<runs::Predictor> make_model_predictor(const std::string& name,
                                                      std::shared_ptr<model::Model> model,
                                                      const metrics::Protocol& protocol,
                                                      int threads) {
  return std::make_unique<ModelPredictor>(name, std::move(model), protocol, threads);
}

ModelMethod make_model_method(const std::string& name, const std::filesystem::path& weights,
                              const metrics::Protocol& protocol, int threads,
                              model::Precision precision) {
  LoadedWeights loaded = load_method_weights(weights, precision);
  ModelMethod method;
  method.provenance = loaded.provenance;
  method.predictor = make_model_predictor(name, std::move(loaded.model), protocol, threads);
  return method;
}

}  // namespace hdc::jobs
