// The methods of an evaluation, built once for every job that scores them (the main job and
// `protocols --diff`) in the main job's order: models, then stored predictions, then the
// built-in baselines, with their names checked before any model is loaded.
#pragma once

#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "io/prediction_store.h"
#include "metrics/protocol.h"
#include "model/precision.h"
#include "runs/predictor.h"
#include "runs/provenance.h"
#include "runs/run_record.h"

namespace hdc::model {
class Model;
}

namespace hdc::jobs {

// A method given by name and file: a model (NAME, weights .h5) or stored predictions (NAME,
// folder or .h5).
using NamedPath = std::pair<std::string, std::filesystem::path>;

struct MethodSpecs {
  std::vector<NamedPath> models;       // --weights NAME=FILE.h5
  std::vector<NamedPath> predictions;  // --pred NAME=PATH
  std::vector<std::string> builtins;   // --method raw | inpaint
  int threads = 0;                     // models' forward passes; 0 = all cores
  model::Precision precision = model::Precision::F32;

  // Empty when valid, else what is wrong, naming the command-line option: a name that cannot
  // become a file name, two names sharing one, an unknown built-in, no method at all.
  std::string invalid_reason() const;
};

class EvaluationMethods {
 public:
  // Loads and hashes each weights file once and opens each store (the libraries' errors name the
  // file); models are prepared for `protocol`'s input rules. JobError for invalid specs.
  EvaluationMethods(const MethodSpecs& specs, const metrics::Protocol& protocol);
  ~EvaluationMethods();
  EvaluationMethods(EvaluationMethods&&) noexcept;
  EvaluationMethods& operator=(EvaluationMethods&&) noexcept;

  // The models follow another protocol's input rules from here on, without loading their
  // weights again (the predictors of earlier protocols are replaced; stores and built-ins do
  // not depend on the protocol).
  void set_protocol(const metrics::Protocol& protocol);

  // In the order above; owned here.
  const std::vector<std::unique_ptr<runs::Predictor>>& predictors() const { return predictors_; }
  // run.json's method entries, in the same order.
  const std::vector<runs::RunMethod>& list() const { return list_; }
  // The models' provenance, by method name.
  const std::map<std::string, runs::WeightsProvenance>& weights() const { return weights_; }
  // The stores of the stored-prediction methods (their files key resumes and fingerprints).
  std::vector<const io::PredictionSource*> stores() const;
  // The names of the model methods (their predictions are kept by default).
  std::vector<std::string> model_names() const;

 private:
  struct LoadedModel;
  MethodSpecs specs_;
  std::vector<LoadedModel> models_;
  std::vector<std::unique_ptr<runs::Predictor>> predictors_;
  std::vector<runs::RunMethod> list_;
  std::map<std::string, runs::WeightsProvenance> weights_;
  std::vector<const io::PredictionSource*> stores_;
};

}  // namespace hdc::jobs
