#include "engine/weight_source.h"

#include "model/error.h"

namespace hdc::model {
namespace {

// Buffers the C++ side recomputes from the config; ignored wherever they appear.
bool is_recomputed_buffer(const std::string& name) {
  auto ends_with = [&](const std::string& suffix) {
    return name.size() >= suffix.size() &&
           name.compare(name.size() - suffix.size(), suffix.size(), suffix) == 0;
  };
  return ends_with("relative_position_index") || ends_with("attn_mask") ||
         ends_with("num_batches_tracked");
}

std::string file_prefix(const std::filesystem::path& path) {
  return "weights file '" + path.string() + "': ";
}

const nlohmann::json& field(const WeightSource& w, const std::string& name) {
  const nlohmann::json& c = w.config();
  auto it = c.find(name);
  if (it == c.end())
    throw ModelError(file_prefix(w.path()) + "config field '" + name + "' is missing");
  return *it;
}

}  // namespace

WeightSource::WeightSource(WeightsFile file) : file_(std::move(file)) {}

Tensor WeightSource::take(const std::string& name, const std::vector<std::int64_t>& shape) {
  used_.insert(name);
  auto it = file_.tensors.find(name);
  if (it == file_.tensors.end()) {
    problems_.push_back("missing tensor '" + name + "' (expected shape " + shape_string(shape) +
                        ")");
    return Tensor(shape);
  }
  if (it->second.shape() != shape) {
    problems_.push_back("tensor '" + name + "' has shape " + shape_string(it->second.shape()) +
                        ", expected " + shape_string(shape));
    return Tensor(shape);
  }
  if (const auto bad = file_.non_finite.find(name); bad != file_.non_finite.end())
    problems_.push_back("tensor '" + name + "' holds " + std::to_string(bad->second) +
                        " non-finite value" + (bad->second == 1 ? "" : "s") + " (NaN or Inf)");
  return it->second;
}

void WeightSource::allow_unused(const std::string& prefix) { unused_prefixes_.push_back(prefix); }

float WeightSource::bn_eps(const std::string& module) {
  const nlohmann::json& all = field(*this, "bn_eps");
  if (!all.is_object())
    throw ModelError(file_prefix(path()) + "config field 'bn_eps' is not an object");
  auto it = all.find(module);
  if (it == all.end() || !it->is_number())
    throw ModelError(file_prefix(path()) + "config field 'bn_eps' has no number for BatchNorm '" +
                     module + "'");
  return it->get<float>();
}

void WeightSource::finish() {
  for (const auto& [name, tensor] : file_.tensors) {
    if (used_.count(name) || is_recomputed_buffer(name)) continue;
    bool allowed = false;
    for (const std::string& p : unused_prefixes_)
      if (name.rfind(p, 0) == 0) allowed = true;
    if (!allowed)
      problems_.push_back("unexpected tensor '" + name + "' " + shape_string(tensor.shape()) +
                          " for arch '" + file_.arch + "' with this config");
  }
  if (problems_.empty()) return;
  std::string msg = file_prefix(path()) + std::to_string(problems_.size()) +
                    (problems_.size() == 1 ? " problem: " : " problems: ");
  const std::size_t shown = 8;  // the first few name the problem; the count says the rest
  for (std::size_t i = 0; i < problems_.size() && i < shown; ++i)
    msg += (i ? "; " : "") + problems_[i];
  if (problems_.size() > shown)
    msg += "; and " + std::to_string(problems_.size() - shown) + " more";
  throw ModelError(msg);
}

int config_int(const WeightSource& w, const std::string& name) {
  const nlohmann::json& v = field(w, name);
  if (!v.is_number_integer() &&
      !(v.is_number() && v.get<double>() == static_cast<int>(v.get<double>())))
    throw ModelError(file_prefix(w.path()) + "config field '" + name + "' is not an integer");
  return v.get<int>();
}

bool config_bool(const WeightSource& w, const std::string& name) {
  const nlohmann::json& v = field(w, name);
  if (!v.is_boolean())
    throw ModelError(file_prefix(w.path()) + "config field '" + name + "' is not a boolean");
  return v.get<bool>();
}

std::vector<int> config_int_list(const WeightSource& w, const std::string& name) {
  const nlohmann::json& v = field(w, name);
  std::vector<int> out;
  if (v.is_array())
    for (const auto& e : v) {
      if (!e.is_number_integer()) break;
      out.push_back(e.get<int>());
    }
  if (!v.is_array() || out.size() != v.size())
    throw ModelError(file_prefix(w.path()) + "config field '" + name +
                     "' is not a list of integers");
  return out;
}

std::string config_string(const WeightSource& w, const std::string& name,
                          const std::string& fallback) {
  auto it = w.config().find(name);
  if (it == w.config().end()) return fallback;
  if (!it->is_string())
    throw ModelError(file_prefix(w.path()) + "config field '" + name + "' is not a string");
  return it->get<std::string>();
}

}  // namespace hdc::model
