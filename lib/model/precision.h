// Arithmetic precision of the runner's convolutions and matrix products. F32 everywhere is the
// default and the one the parity tests hold to upstream. BF16 feeds the convolutions and linear
// layers bfloat16 inputs and weights (8-bit mantissa) with float32 accumulation and outputs, on
// the CPU's bf16 dot-product or AMX units (oneDNN picks them at run time); everything else
// (attention, norms, the scan, transposed convolutions, the few-channel loops) stays float32.
#pragma once

#include <string>

namespace hdc::model {

enum class Precision { F32, BF16 };

// "fp32" | "bf16"; anything else is a ModelError naming the value.
Precision parse_precision(const std::string& name);
const char* precision_name(Precision p);

// Whether this CPU has native bf16 arithmetic (AVX512-BF16 or AMX). Without it oneDNN would
// emulate bf16 far slower than float32, so the runner refuses BF16 there.
bool bf16_supported();

// The precision of the kernels built and run on this thread while it lives (Model::forward sets
// it for its pass); F32 outside any scope.
class PrecisionScope {
 public:
  explicit PrecisionScope(Precision p);
  ~PrecisionScope();
  PrecisionScope(const PrecisionScope&) = delete;
  PrecisionScope& operator=(const PrecisionScope&) = delete;

 private:
  Precision previous_;
};
Precision current_precision();

}  // namespace hdc::model
