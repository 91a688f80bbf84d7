// Hands the tensors of a weights file to the layers that need them while checking each name and
// shape against what the architecture expects. Problems are collected while the whole network is
// built and reported together in one line by finish(), so a user sees every missing, extra or
// mis-shaped tensor at once.
#pragma once

#include <map>
#include <set>
#include <string>
#include <vector>

#include "model/weights_file.h"

namespace hdc::model {

class WeightSource {
 public:
  explicit WeightSource(WeightsFile file);

  // The tensor `name` with exactly `shape`. A missing or mis-shaped tensor is recorded as a
  // problem and a zero tensor of the expected shape is returned so building can go on.
  Tensor take(const std::string& name, const std::vector<std::int64_t>& shape);

  // Tensors under these prefixes exist in upstream checkpoints but are unused by inference
  // (classifier heads); they are accepted and dropped.
  void allow_unused(const std::string& prefix);

  // eps of the BatchNorm whose parameters live under `module` (config field bn_eps.<module>).
  float bn_eps(const std::string& module);

  const nlohmann::json& config() const { return file_.config; }
  const std::filesystem::path& path() const { return file_.path; }

  // Throws ModelError listing all problems (missing, mis-shaped, unexpected tensors) if any.
  void finish();

 private:
  WeightsFile file_;
  std::set<std::string> used_;
  std::vector<std::string> unused_prefixes_;
  std::vector<std::string> problems_;
};

// Config-field readers that throw ModelError naming the file and field.
int config_int(const WeightSource& w, const std::string& field);
bool config_bool(const WeightSource& w, const std::string& field);
std::vector<int> config_int_list(const WeightSource& w, const std::string& field);
std::string config_string(const WeightSource& w, const std::string& field,
                          const std::string& fallback);

}  // namespace hdc::model
