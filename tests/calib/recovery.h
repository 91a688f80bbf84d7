// Whether the alignment checks recovered a generated frame's injected error (scene_generator.h),
// with the tolerances: rotation 0.1 deg, translation 1 mm, scale 0.002, shifts 0.5 px;
// aligned frames `ok` with no false alarm. Where the geometry leaves directions unobserved (a
// bare table), the observable part is compared: the raw table plane's normal and offset.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "calib/frame_alignment.h"
#include "scene_generator.h"

namespace hdc::calib::testing {

struct Tolerances {
  double rot_deg = 0.1;
  double trans_mm = 1.0;
  double scale = 0.002;
  double px = 0.5;
};

struct Verdict {
  bool recovered = false;
  bool false_alarm = false;  // aligned frame flagged (or with a units finding)
  bool rms_raised = false;   // an ok/flagged frame whose depth rms_after > rms_before
  bool ambiguous = false;    // shift frame: rgb-to-depth said `insufficient` (ambiguous offset)
  std::string detail;        // what was measured against what was injected
};

Verdict judge(const GeneratedFrame& g, const FrameAlignment& a, const Tolerances& t = {});

// The index-th frame of the sweep: error kinds in turn, then the two layouts, then 0..3 opaque
// objects (every combination within 56 frames), each with its own seed and magnitudes. The
// rest of the scene (image size, viewpoint ranges, noise) comes from `base`.
struct SweepCase {
  SceneSpec spec;
  Injection injection;
};
SweepCase sweep_case(int index, const SceneSpec& base = {});

// Recovered / total per error kind, false alarms on aligned frames, rms violations.
class RecoveryTable {
 public:
  void add(ErrorKind kind, const Verdict& v);
  std::string text() const;
  int total() const;
  int recovered() const;
  int false_alarms() const { return false_alarms_; }
  int rms_raised() const { return rms_raised_; }

 private:
  std::map<ErrorKind, std::pair<int, int>> counts_;  // recovered, total
  int false_alarms_ = 0;
  int aligned_ = 0;
  int rms_raised_ = 0;
  int ambiguous_ = 0;
};

}  // namespace hdc::calib::testing
