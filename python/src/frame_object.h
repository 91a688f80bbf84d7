// What the module's Frame and Dataset objects hold: a decoded io::Frame plus where it came from
// (the dataset selection and the frame's index in it), which the Evaluator needs to order frames
// and to write the run's fingerprint exactly as the main job does.
#pragma once

#include <pybind11/pybind11.h>

#include <cstddef>
#include <memory>

#include "io/dataset.h"
#include "io/frame.h"

namespace hdc::python {

struct FrameObject {
  io::Frame frame;
  // The selection the frame was loaded from; null for a frame built from arrays.
  std::shared_ptr<const io::DatasetOptions> selection;
  std::size_t index = 0;  // in that selection (dataset order)
};

}  // namespace hdc::python
