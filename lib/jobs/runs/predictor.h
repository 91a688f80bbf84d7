// What the evaluation loop scores: a source of one depth prediction per frame. Stored
// predictions, the built-in baselines and model inference (jobs/model_method.h) implement this.
#pragma once

#include <memory>
#include <opencv2/core.hpp>
#include <string>

#include "io/frame.h"
#include "io/prediction_store.h"
#include "metrics/protocol.h"
#include "metrics/scoring_reference.h"

namespace hdc::runs {

// The run engine works in lib/metrics' terms (protocols, per-frame metrics, accumulators).
using namespace hdc::metrics;

class Predictor {
 public:
  virtual ~Predictor() = default;

  virtual const std::string& name() const = 0;       // the method name in every output
  virtual std::string kind() const = 0;              // "store" | "raw" | "inpaint" | ...
  virtual std::string source() const { return {}; }  // e.g. the store path, for provenance
  // Whether predict() reads frame.rgb (the loop decodes RGB only when some method does).
  virtual bool needs_rgb() const { return false; }

  // The prediction for `frame` (native resolution) as CV_32FC1 metres at any resolution; the
  // loop resizes it to the scoring size. `reference` is the frame prepared by the protocol.
  // Called concurrently from several threads. Throws io::IoError or MetricsError naming the
  // frame (and file) when no prediction can be produced.
  virtual cv::Mat predict(const io::Frame& frame, const ScoringReference& reference) const = 0;

  // Returns once the method predicts at its steady speed: a model finishes the preparation for
  // its input size that began when it was made (jobs/model_method.h). The evaluation loop
  // waits for every method before its clock starts, so that frames/s and the ETA are the
  // loop's rate from the first frame on. Throws what predict() would throw for that reason.
  virtual void wait_until_ready() const {}
};

// Predictions read from a PredictionSource (folder or HDF5 store) by frame id.
std::unique_ptr<Predictor> make_store_predictor(std::string name,
                                                std::unique_ptr<io::PredictionSource> source);

// `raw`: the sensor depth itself, prepared as the protocol prepares model input
// (prepare_input_depth) and resized to the scoring size; holes stay 0 and score as failures.
std::unique_ptr<Predictor> make_raw_predictor(std::string name = "raw");

// `inpaint`: a classical baseline. At the scoring size, take the prepared sensor depth D
// (reference.input_depth); holes H = (D == 0) OR (resized object mask > 0) (sensor depth on
// transparent objects is wrong, so it is discarded too); fill H with
// cv::inpaint(D, H, radius = 5 px, cv::INPAINT_NS) on the CV_32F metres directly. Pixels
// outside H keep D. (Navier-Stokes, not Telea: OpenCV 4.6's Telea on float images overshoots,
// e.g. it fills a hole in a constant 0.6 m field with values from -0.35 to 3.07 m.) A frame with no
// known pixel gives all zeros (every pixel a failure).
inline constexpr double kInpaintRadius = 5.0;
std::unique_ptr<Predictor> make_inpaint_predictor(std::string name = "inpaint");

}  // namespace hdc::runs
