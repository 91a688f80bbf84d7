// hdc_eval.Evaluator: per-frame scores collected from a Python loop and aggregated by the same
// library code as the main job (aggregate_frames), written as the same OUTDIR (summary.json,
// per_frame.csv, summary.csv, frames.csv, frame_scores.jsonl, run.json and, with kept
// predictions, predictions.h5, then complete.json) through the jobs' output folder life cycle, so
// `hdc-eval report --from` and `hdc-eval merge` read it.
#include <pybind11/stl.h>

#include <algorithm>
#include <filesystem>
#include <map>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "arrays.h"
#include "bindings.h"
#include "core/build_info.h"
#include "core/file_names.h"
#include "frame_object.h"
#include "io/prediction_store.h"
#include "jobs/error.h"
#include "jobs/evaluation_outdir.h"
#include "jobs/output_folder.h"
#include "json_values.h"
#include "metrics/error.h"
#include "protocol_object.h"
#include "runs/evaluation.h"
#include "runs/output_writer.h"
#include "runs/provenance.h"
#include "runs/run_record.h"
#include "scoring.h"

namespace hdc::python {
namespace py = pybind11;
namespace fs = std::filesystem;
namespace {

// Methods scored from Python code: recorded with this kind in summary.json and run.json.
constexpr const char* kPythonKind = "python";

class Evaluator {
 public:
  Evaluator(metrics::Protocol protocol, std::vector<std::string> methods, bool keep_predictions,
            metrics::ExtraOptions extra)
      : protocol_(std::move(protocol)),
        methods_(std::move(methods)),
        keep_(keep_predictions),
        extra_(extra) {
    if (methods_.empty()) throw metrics::MetricsError("Evaluator: no method names given");
    // The main job's rule: names become error-map files and predictions.h5 groups.
    if (const auto clash = core::file_name_collision(methods_))
      throw metrics::MetricsError("Evaluator: methods '" + clash->first + "' and '" +
                                  clash->second +
                                  "' would share their error-map files; rename one");
    for (std::size_t k = 0; k < methods_.size(); ++k) {
      if (const std::string why = core::invalid_method_name(methods_[k]); !why.empty())
        throw metrics::MetricsError("Evaluator: " + why);
      if (!method_index_.emplace(methods_[k], k).second)
        throw metrics::MetricsError("Evaluator: method " + methods_[k] + " given twice");
    }
  }

  // Scores `prediction` for `frame` under the method; thread-safe (scoring runs unlocked).
  ScoredPrediction add(const std::string& method, const FrameObject& f, const cv::Mat& prediction) {
    const auto k = method_index_.find(method);
    if (k == method_index_.end()) {
      std::string names;
      for (const auto& n : methods_) names += (names.empty() ? "" : ", ") + n;
      throw metrics::MetricsError("Evaluator: unknown method '" + method + "' (methods: " + names +
                                  ")");
    }
    const io::Frame& frame = f.frame;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      check_selection(f);
      const auto it = frames_.find(frame.id);
      if (it != frames_.end() && it->second.added[k->second])
        throw metrics::MetricsError("frame " + frame.id + ": method " + method + " added twice");
    }
    const metrics::ScoringReference reference = metrics::prepare_reference(frame, protocol_);
    ScoredPrediction scored =
        score_prediction(prediction, frame, reference, protocol_, extra_, "method " + method);

    std::lock_guard<std::mutex> lock(mutex_);
    auto [it, inserted] = frames_.try_emplace(frame.id);
    Entry& e = it->second;
    if (inserted) {
      e.index = f.index;
      e.results.frame_id = frame.id;
      e.results.camera = frame.camera;
      e.results.scene_type = frame.scene_type;
      e.results.objects = frame.objects;
      e.results.methods.resize(methods_.size());
      e.added.assign(methods_.size(), false);
      e.predictions.resize(methods_.size());
    }
    if (e.added[k->second])
      throw metrics::MetricsError("frame " + frame.id + ": method " + method + " added twice");
    e.added[k->second] = true;
    e.results.methods[k->second].score = scored.score;
    e.results.methods[k->second].extra = scored.extra;
    if (keep_) e.predictions[k->second] = prediction.clone();
    return scored;
  }

  // The evaluation of every frame added so far, aggregated in dataset order as evaluate() does.
  // A method not added for some frame counts that frame as skipped.
  runs::EvaluationResult result(std::vector<metrics::FrameResults>* frames_out = nullptr) const {
    std::lock_guard<std::mutex> lock(mutex_);
    if (frames_.empty()) throw metrics::MetricsError("Evaluator: no frame added yet");
    runs::EvaluationResult result;
    result.dataset = dataset_name_;
    result.protocol = resolved_protocol();
    result.selected = frames_.size();
    for (const auto& name : methods_)
      result.methods.push_back(runs::empty_method_result(name, kPythonKind, "", result.protocol));
    std::vector<const Entry*> order;
    for (const auto& [id, e] : frames_) order.push_back(&e);
    std::sort(order.begin(), order.end(), [](const Entry* a, const Entry* b) {
      return a->index != b->index ? a->index < b->index : a->results.frame_id < b->results.frame_id;
    });
    std::vector<metrics::FrameResults> frames;
    for (std::size_t i = 0; i < order.size(); ++i) {
      metrics::FrameResults r = order[i]->results;
      r.position = i;
      for (std::size_t k = 0; k < methods_.size(); ++k)
        if (!order[i]->added[k])
          r.methods[k].error =
              "frame " + r.frame_id + ": no prediction added for method " + methods_[k];
      frames.push_back(std::move(r));
    }
    if (frames_out) *frames_out = frames;
    runs::aggregate_frames(result, std::move(frames));
    return result;
  }

  runs::Provenance provenance(const std::string& command) const {
    runs::Provenance p;
    p.hdc_eval_version = hdc::core::hdc_eval_version();
    p.git_commit = hdc::core::git_commit();
    if (selection_) p.dataset_root = fs::absolute(selection_->root).lexically_normal().string();
    p.command = command;
    return p;
  }

  void write(const fs::path& out, const std::string& command, bool restart, bool report) const {
    std::vector<metrics::FrameResults> frames;
    const runs::EvaluationResult r = result(&frames);
    runs::Provenance p = provenance(command);
    p.date = runs::utc_timestamp();
    std::lock_guard<std::mutex> lock(mutex_);
    io::DatasetOptions dataset = selection_ ? *selection_ : io::DatasetOptions{};
    metrics::Protocol protocol = protocol_;
    metrics::resolve_frame_set(protocol, dataset);
    std::vector<runs::RunMethod> methods;
    for (const auto& name : methods_) methods.push_back({name, kPythonKind, "", "", "", ""});
    const std::vector<std::string> kept = keep_ ? methods_ : std::vector<std::string>{};
    runs::RunDescription run;
    run.fingerprint = runs::run_fingerprint(dataset, protocol, methods, kept, {}, "fail", 0, 1);
    if (extra_.enabled)
      run.fingerprint.extra_metrics =
          runs::RunFingerprint::ExtraMetrics{extra_.aligned, extra_.geometry.max_chamfer_points};
    run.selection = runs::run_selection(r);

    // The main job's folder life cycle: locked, never over another result unless restart, the
    // marker last. An Evaluator's fingerprint does not cover the frames it was given, so even
    // the same fingerprint does not replace a finished folder silently.
    std::unique_ptr<io::Dataset> report_dataset;
    if (report) {
      // The error maps show the predictions, and their panels the frames as scored.
      if (!keep_)
        throw jobs::JobError("write(" + out.string() +
                             ", report=True): the report's error maps need the predictions; "
                             "create the Evaluator with keep_predictions=True");
      if (!selection_)
        throw jobs::JobError("write(" + out.string() +
                             ", report=True): the frames come from no dataset reader, so the "
                             "report's panels cannot be loaded");
      report_dataset = io::open_dataset(*selection_);
    }
    jobs::OutputFolder folder(out, "write");
    folder.claim(jobs::kEvaluationKind, runs::to_json(run.fingerprint),
                 {.restart = restart, .same_may_replace = false, .restart_hint = "restart=True"});
    const auto write_run_files = [&] {
      if (keep_) {
        io::PredictionStoreWriter writer(out / "predictions.h5");
        writer.set_methods(kept);
        for (const auto& f : frames) {
          const Entry& e = frames_.at(f.frame_id);
          for (std::size_t k = 0; k < methods_.size(); ++k) {
            if (!e.added[k]) continue;
            cv::Mat m = e.predictions[k];
            if (m.type() != CV_32FC1) m.convertTo(m, CV_32F);
            writer.write(methods_[k] + "/" + f.frame_id, m);
          }
        }
        writer.finish();
      }
      std::vector<const metrics::FrameResults*> order;
      for (const auto& f : frames) order.push_back(&f);
      runs::write_run_record(out, std::move(order), run);
    };
    jobs::finish_evaluation_outdir(folder, write_run_files,
                                   {&r, &p, &run.fingerprint, report_dataset.get(), {}});
  }

  std::size_t frames() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return frames_.size();
  }

  // True the first time a units finding is reported for `method`.
  bool first_units_finding(const std::string& method) {
    std::lock_guard<std::mutex> lock(mutex_);
    return units_warned_.insert(method).second;
  }
  const std::vector<std::string>& methods() const { return methods_; }
  bool keeps_predictions() const { return keep_; }
  const metrics::Protocol& protocol() const { return protocol_; }

 private:
  struct Entry {
    std::size_t index = 0;  // in the dataset selection
    metrics::FrameResults results;
    std::vector<bool> added;
    std::vector<cv::Mat> predictions;  // with keep_predictions
  };

  // Every frame must come from one dataset selection (the run's fingerprint names it).
  void check_selection(const FrameObject& f) {
    if (frames_.empty() && !selection_) {
      // A protocol that defines its frame set (the ClearGrasp real ones) needs exactly that
      // selection, as the main job's --subset.
      if (!protocol_.frame_set.empty() && f.selection) {
        const std::set<std::string> wanted(protocol_.frame_set.begin(), protocol_.frame_set.end());
        const std::set<std::string> given(f.selection->subsets.begin(), f.selection->subsets.end());
        if (wanted != given) {
          std::string names;
          for (const auto& n : protocol_.frame_set) names += (names.empty() ? "" : ", ") + n;
          throw metrics::MetricsError("frame " + f.frame.id + ": protocol " + protocol_.name +
                                      " is defined on the subsets " + names +
                                      "; open the dataset with exactly those");
        }
      }
      selection_ = f.selection;
      dataset_name_ = f.frame.dataset;
      return;
    }
    const bool same =
        f.frame.dataset == dataset_name_ &&
        (f.selection == selection_ ||
         (f.selection && selection_ && f.selection->root == selection_->root &&
          f.selection->split == selection_->split && f.selection->camera == selection_->camera &&
          f.selection->subsets == selection_->subsets));
    if (!same)
      throw metrics::MetricsError("frame " + f.frame.id +
                                  ": from another dataset selection than the frames added before "
                                  "(one Evaluator evaluates one selection)");
  }

  metrics::Protocol resolved_protocol() const {
    metrics::Protocol p = protocol_;
    io::DatasetOptions dataset = selection_ ? *selection_ : io::DatasetOptions{};
    if (dataset.dataset.empty()) dataset.dataset = dataset_name_;
    metrics::resolve_frame_set(p, dataset);
    return p;
  }

  metrics::Protocol protocol_;
  std::vector<std::string> methods_;
  std::map<std::string, std::size_t> method_index_;
  bool keep_;
  metrics::ExtraOptions extra_;
  mutable std::mutex mutex_;
  std::map<std::string, Entry> frames_;
  std::set<std::string> units_warned_;
  std::shared_ptr<const io::DatasetOptions> selection_;
  std::string dataset_name_;
};

// The Python process's command line, shell-quoted, for the provenance block.
std::string python_command() {
  py::module_ sys = py::module_::import("sys");
  std::vector<std::string> args = {sys.attr("executable").cast<std::string>()};
  for (const py::handle a : sys.attr("argv")) args.push_back(py::str(a));
  std::vector<const char*> argv;
  for (const auto& a : args) argv.push_back(a.c_str());
  return runs::quoted_command_line(static_cast<int>(argv.size()), argv.data());
}

}  // namespace

void register_evaluator(py::module_& m) {
  py::class_<Evaluator>(m, "Evaluator",
                        "Collects per-frame scores under one protocol for the named methods and "
                        "aggregates them exactly as the main job does.")
      .def(py::init([](const py::handle& protocol, std::vector<std::string> methods,
                       bool keep_predictions, bool extra_metrics, bool aligned) {
             return new Evaluator(protocol_argument(protocol), std::move(methods), keep_predictions,
                                  extra_options(extra_metrics, aligned));
           }),
           py::arg("protocol"), py::arg("methods"), py::arg("keep_predictions") = false,
           py::arg("extra_metrics") = false, py::arg("aligned") = false,
           "protocol: a Protocol or a name; methods: the method names; keep_predictions: keep "
           "every prediction for write()'s predictions.h5 (memory!), which `hdc-eval merge` "
           "needs to draw its error maps; extra_metrics / aligned: also the main job's "
           "--extra-metrics / --aligned metrics, per frame and in summary() and write()")
      .def(
          "add",
          [](Evaluator& e, const std::string& method, const FrameObject& frame,
             const py::handle& pred) {
            py::object holder;
            const cv::Mat prediction = depth_from_python(pred, holder, "frame " + frame.frame.id);
            ScoredPrediction scored;
            {
              py::gil_scoped_release release;
              scored = e.add(method, frame, prediction);
            }
            // Once per method, as the main job prints it once per method.
            if (!scored.score.units.empty() && e.first_units_finding(method))
              warn_units(scored, "method " + method + ", frame " + frame.frame.id);
            return per_frame_values(frame.frame.id, scored);
          },
          py::arg("method"), py::arg("frame"), py::arg("pred"),
          "scores `pred` (as hdc_eval.score) for `frame` under `method`; returns its "
          "per_frame.csv values")
      .def(
          "summary",
          [](const Evaluator& e) {
            const runs::EvaluationResult r = e.result();
            return to_python(runs::summary_json(r, e.provenance(python_command())));
          },
          "summary.json as a dict (methods -> metrics, pooled, whole_image, depth_bins, ...)")
      .def(
          "write",
          [](const Evaluator& e, const std::string& out, bool restart,
             const std::optional<bool>& report) {
            const std::string command = python_command();
            py::gil_scoped_release release;
            e.write(out, command, restart, report.value_or(e.keeps_predictions()));
          },
          py::arg("outdir"), py::arg("restart") = false, py::arg("report") = py::none(),
          "writes OUTDIR as the main job does: summary.json, per_frame.csv, summary.csv, "
          "frames.csv, frame_scores.jsonl, run.json, with keep_predictions predictions.h5 and "
          "the report (report.html, its tables and error_maps/; report=False leaves it out, as "
          "--no-report; report=True needs keep_predictions), then complete.json. A folder "
          "holding a result (this Evaluator's or another run's) or locked by a running job is "
          "refused (hdc_eval.JobError) unless restart=True, which first removes the files the "
          "earlier run wrote")
      .def("__len__", &Evaluator::frames, "frames added")
      .def_property_readonly("methods", &Evaluator::methods)
      .def_property_readonly("protocol", &Evaluator::protocol);
}

}  // namespace hdc::python
