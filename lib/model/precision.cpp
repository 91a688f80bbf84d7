#include "model/precision.h"

#include "model/error.h"

namespace hdc::model {
namespace {
thread_local Precision current = Precision::F32;
}  // namespace

Precision parse_precision(const std::string& name) {
  if (name == "fp32" || name == "f32") return Precision::F32;
  if (name == "bf16") return Precision::BF16;
  throw ModelError("unknown precision '" + name + "' (expected fp32 or bf16)");
}

const char* precision_name(Precision p) { return p == Precision::BF16 ? "bf16" : "fp32"; }

PrecisionScope::PrecisionScope(Precision p) : previous_(current) { current = p; }
PrecisionScope::~PrecisionScope() { current = previous_; }
Precision current_precision() { return current; }

}  // namespace hdc::model
