// Model inference as an evaluation method: a weights file run by the CPU runner (lib/model) on
// every frame, preprocessed the way the TransCG-family networks were trained, with the weights'
// provenance (SHA-256, architecture, fusion flags, precision) for run.json and summary.json.
#pragma once

#include <filesystem>
#include <memory>
#include <string>

#include "model/precision.h"
#include "runs/predictor.h"
#include "runs/provenance.h"

namespace hdc::model {
class Model;
}

namespace hdc::jobs {

struct ModelMethod {
  std::unique_ptr<runs::Predictor> predictor;
  runs::WeightsProvenance provenance;  // file, sha256, arch, SMFM / BTMFM flags
};

// Loads `weights` (throws model::ModelError / io::IoError naming the file). Per frame: RGB
// brought to the protocol's model input size by its rgb_input rule (8-bit bilinear, float32
// bilinear or float32 nearest; cv::INTER_LINEAR) and divided by 255;
// sensor depth resized with the floor nearest rule and prepared by the protocol
// (prepare_input_depth); one forward pass with `threads` threads; the (H, W) output in metres
// is the prediction (the loop resizes it to the scoring size). Inference runs one frame at a
// time (the runner parallelises inside a frame) while other frames decode and score. Loading
// also starts preparing the model for the protocol's input size (model::Model::prepare) on the
// thread that runs its passes, so that the first frame runs at the steady-state speed.
// `precision` as in model::Model::set_precision (BF16 without CPU support: model::ModelError).
ModelMethod make_model_method(const std::string& name, const std::filesystem::path& weights,
                              const metrics::Protocol& protocol, int threads,
                              model::Precision precision = model::Precision::F32);

// A weights file loaded and hashed once, for jobs that build its predictor for several protocols
// (protocols --diff).
struct LoadedWeights {
  std::shared_ptr<model::Model> model;
  runs::WeightsProvenance provenance;
};
// Loads `weights` at `precision` (errors as make_model_method's).
LoadedWeights load_method_weights(const std::filesystem::path& weights,
                                  model::Precision precision = model::Precision::F32);
// The predictor make_model_method builds, over a loaded model. A later predictor of the same
// model replaces it: the two must not run at the same time.
std::unique_ptr<runs::Predictor> make_model_predictor(const std::string& name,
                                                      std::shared_ptr<model::Model> model,
                                                      const metrics::Protocol& protocol,
                                                      int threads);

// Hex SHA-256 of a file (throws io::IoError naming it).
std::string file_sha256(const std::filesystem::path& file);

}  // namespace hdc::jobs
