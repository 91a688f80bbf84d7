// hdc_eval.Protocol: a metrics::Protocol bound through its JSON form (every field, whatever the
// library adds later, is an attribute and appears in repr and to_dict()).
#pragma once

#include <pybind11/pybind11.h>

#include "metrics/protocol.h"

namespace hdc::python {

// A Protocol object, or a protocol name (its published defaults).
metrics::Protocol protocol_argument(const pybind11::handle& value);

}  // namespace hdc::python
