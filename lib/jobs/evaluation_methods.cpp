#include "jobs/evaluation_methods.h"

#include "core/file_names.h"
#include "jobs/error.h"
#include "jobs/model_method.h"
#include "model/model.h"

namespace hdc::jobs {
namespace fs = std::filesystem;

struct EvaluationMethods::LoadedModel {
  std::string name;
  LoadedWeights weights;
};

std::string MethodSpecs::invalid_reason() const {
  // Names become file names (error maps) and HDF5 groups: each must be usable, and no two may
  // give the same file name. Checked before any work, so no model runs for a name that would
  // fail at the end.
  std::vector<std::string> names;
  for (const auto& [option, list] : {std::pair{"--weights", &models}, {"--pred", &predictions}})
    for (const auto& [name, path] : *list) {
      if (const std::string why = core::invalid_method_name(name); !why.empty())
        return std::string(option) + " " + name + "=...: " + why;
      names.push_back(name);
    }
  for (const std::string& m : builtins) {
    if (m != "raw" && m != "inpaint")
      return "--method '" + m + "': built-in methods are raw and inpaint";
    names.push_back(m);
  }
  if (names.empty()) return "no method to evaluate (give --weights, --pred or --method)";
  // The models run with these threads (model::RunOptions' range).
  if (threads < 0 || threads > model::RunOptions::kMaxThreads)
    return "--threads " + std::to_string(threads) + ": expected 0 (all cores) to " +
           std::to_string(model::RunOptions::kMaxThreads);
  if (const auto clash = core::file_name_collision(names))
    return "methods '" + clash->first + "' and '" + clash->second +
           "' would share their error-map files (" + core::file_name_part(clash->first) +
           "__*.png); rename one";
  return {};
}

EvaluationMethods::EvaluationMethods(const MethodSpecs& specs, const metrics::Protocol& protocol)
    : specs_(specs) {
  if (const std::string why = specs.invalid_reason(); !why.empty()) throw JobError(why);
  for (const auto& [name, file] : specs.models) {
    LoadedModel loaded{name, load_method_weights(file, specs.precision)};
    weights_[name] = loaded.weights.provenance;
    predictors_.push_back(
        make_model_predictor(name, loaded.weights.model, protocol, specs.threads));
    const runs::WeightsProvenance& p = loaded.weights.provenance;
    list_.push_back({name, "model", predictors_.back()->source(), p.sha256, p.precision, ""});
    models_.push_back(std::move(loaded));
  }
  for (const auto& [name, path] : specs.predictions) {
    std::unique_ptr<io::PredictionSource> source = io::PredictionSource::open(path, name);
    stores_.push_back(source.get());
    predictors_.push_back(runs::make_store_predictor(name, std::move(source)));
    list_.push_back({name, predictors_.back()->kind(), predictors_.back()->source(), "", "",
                     fs::absolute(path).lexically_normal().string()});
  }
  for (const std::string& m : specs.builtins) {
    predictors_.push_back(m == "raw" ? runs::make_raw_predictor() : runs::make_inpaint_predictor());
    list_.push_back({predictors_.back()->name(), predictors_.back()->kind(),
                     predictors_.back()->source(), "", "", ""});
  }
}

EvaluationMethods::~EvaluationMethods() = default;
EvaluationMethods::EvaluationMethods(EvaluationMethods&&) noexcept = default;
EvaluationMethods& EvaluationMethods::operator=(EvaluationMethods&&) noexcept = default;

void EvaluationMethods::set_protocol(const metrics::Protocol& protocol) {
  // Models come first in predictors_; the old predictor goes before its successor is built, so
  // that one model is never driven by two predictors.
  for (std::size_t k = 0; k < models_.size(); ++k) {
    predictors_[k].reset();
    predictors_[k] =
        make_model_predictor(models_[k].name, models_[k].weights.model, protocol, specs_.threads);
  }
}

std::vector<const io::PredictionSource*> EvaluationMethods::stores() const { return stores_; }

std::vector<std::string> EvaluationMethods::model_names() const {
  std::vector<std::string> names;
  for (const auto& m : models_) names.push_back(m.name);
  return names;
}

}  // namespace hdc::jobs
