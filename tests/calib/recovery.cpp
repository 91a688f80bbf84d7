#include "recovery.h"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <iterator>
#include <numbers>
#include <sstream>

namespace hdc::calib::testing {
namespace {

Eigen::Matrix3d rotation_of(const std::array<double, 3>& w) {
  const Eigen::Vector3d v(w[0], w[1], w[2]);
  return v.norm() < 1e-15 ? Eigen::Matrix3d::Identity()
                          : Eigen::AngleAxisd(v.norm(), v.normalized()).toRotationMatrix();
}

double angle_deg(const Eigen::Matrix3d& r) {
  return Eigen::AngleAxisd(r).angle() * 180.0 / std::numbers::pi;
}

std::string fmt(double v, int precision = 3) {
  std::ostringstream s;
  s << std::fixed << std::setprecision(precision) << v;
  return s.str();
}

bool all_solved_or_flagged(const FrameAlignment& a) {
  return a.status == CheckStatus::ok || a.status == CheckStatus::flagged;
}

// Depth figures against the injected pose and scale: the whole pose where every parameter was
// observed; otherwise the raw table plane (normal and offset) each pose predicts.
// Whether the injected depth error is visible at all: the whole pose where every parameter is
// observed, otherwise the raw table plane's tilt and offset along its normal.
bool depth_error_visible(const GeneratedFrame& g, const FrameAlignment& a, const Tolerances& t) {
  const Injection& e = g.injected;
  const AlignmentThresholds limits;
  if (a.depth.status == CheckStatus::ok && !a.depth.unobserved.empty()) {
    const Eigen::Matrix3d r_inj =
        Eigen::AngleAxisd(e.rotation_deg * std::numbers::pi / 180.0, e.rotation_axis.normalized())
            .matrix();
    const Eigen::Vector3d& n = g.table_normal;
    const double tilt =
        std::acos(std::clamp(n.dot(r_inj.transpose() * n), -1.0, 1.0)) * 180.0 / std::numbers::pi;
    const double offset =
        (g.table_offset_m - n.dot(e.translation_m)) / e.depth_scale - g.table_offset_m;
    return tilt > limits.rot_deg + t.rot_deg ||
           std::abs(offset) * 1000 > limits.trans_mm + t.trans_mm;
  }
  return e.rotation_deg > limits.rot_deg + t.rot_deg ||
         e.translation_m.norm() * 1000 > limits.trans_mm + t.trans_mm ||
         std::abs(e.depth_scale - 1.0) > limits.scale + t.scale;
}

bool depth_matches(const GeneratedFrame& g, const FrameAlignment& a, const Tolerances& t,
                   std::string* detail) {
  const DepthAlignment& d = a.depth;
  const Injection& e = g.injected;
  if (d.status != CheckStatus::ok) {
    *detail += "depth " + std::string(to_string(d.status)) + " (" + d.reason + ")";
    return false;
  }
  const Eigen::Matrix3d r_inj =
      Eigen::AngleAxisd(e.rotation_deg * std::numbers::pi / 180.0, e.rotation_axis.normalized())
          .matrix();
  const Eigen::Matrix3d r_rec = rotation_of(d.angle_axis);
  const Eigen::Vector3d t_inj = e.translation_m;
  const Eigen::Vector3d t_rec(d.translation_m[0], d.translation_m[1], d.translation_m[2]);
  const double s_inj = e.depth_scale / e.units;
  const double units_inj = 1.0 / e.units;
  bool ok = std::abs(d.units.factor / units_inj - 1.0) < 1e-3;
  const double s_rel_rec = d.scale / d.units.factor, s_rel_inj = s_inj / units_inj;
  *detail += "rot " + fmt(d.rotation_deg) + " (inj " + fmt(e.rotation_deg) + ") deg, trans " +
             fmt(d.translation_mm, 2) + " (inj " + fmt(t_inj.norm() * 1000, 2) + ") mm, scale " +
             fmt(d.scale, 5) + " (inj " + fmt(s_inj, 5) + "), units " + fmt(d.units.factor, 4) +
             ", observed " + std::to_string(d.observed_parameters);
  if (!d.second_fit.empty()) *detail += ", second fit " + d.second_fit;
  const bool full = d.unobserved.empty();
  if (full) {
    ok = ok && angle_deg(r_rec.transpose() * r_inj) <= t.rot_deg &&
         (t_rec - t_inj).norm() * 1000.0 <= t.trans_mm &&
         std::abs(s_rel_rec - s_rel_inj) <= t.scale;
  } else {
    // Raw plane of each pose: n . (R s P + t) = d  =>  (R^T n) . P = (d - n . t) / s.
    const Eigen::Vector3d& n = g.table_normal;
    const double off = g.table_offset_m;
    const Eigen::Vector3d n_inj = r_inj.transpose() * n, n_rec = r_rec.transpose() * n;
    const double tilt =
        std::acos(std::clamp(n_inj.dot(n_rec), -1.0, 1.0)) * 180.0 / std::numbers::pi;
    const double o_inj = (off - n.dot(t_inj)) / s_rel_inj, o_rec = (off - n.dot(t_rec)) / s_rel_rec;
    *detail += ", plane tilt error " + fmt(tilt) + " deg, offset error " +
               fmt((o_rec - o_inj) * 1000, 2) + " mm";
    ok = ok && tilt <= t.rot_deg && std::abs(o_rec - o_inj) * 1000.0 <= t.trans_mm;
  }
  return ok;
}

bool shift_matches(const EdgeAlignment& e, double dx, double dy, double tol, const char* name,
                   std::string* detail) {
  *detail += std::string(name) + " (" + fmt(e.dx_px, 2) + ", " + fmt(e.dy_px, 2) + ") vs (" +
             fmt(dx, 2) + ", " + fmt(dy, 2) + ") " + std::string(to_string(e.status)) +
             " (cost ratio " + fmt(e.ambiguity, 2) + ", offset error " + fmt(e.offset_error_px, 2) +
             " px); ";
  return e.status == CheckStatus::ok && std::abs(e.dx_px - dx) <= tol &&
         std::abs(e.dy_px - dy) <= tol;
}

// Both colour checks against the offsets the injection implies: rgb-to-mask must find its offset;
// rgb-to-depth must find its offset, or rightly say it cannot: without opaque objects (or with
// fewer depth edge points than the check needs) the raw depth has no discontinuities to compare
// with the RGB edges (holes are not edges), and where the
// colour image shows too little of the depth boundary the check must say the offset is ambiguous
// (`insufficient`) rather than report a texture match.
bool colour_offsets_match(const GeneratedFrame& g, const FrameAlignment& a, double mask_dx,
                          double mask_dy, double depth_dx, double depth_dy, double tol,
                          Verdict* v) {
  const bool mask_ok = shift_matches(a.rgb_to_mask, mask_dx, mask_dy, tol, "mask", &v->detail);
  // Without opaque objects, or where the few there are leave fewer depth edge points than the
  // check needs (one small box whose only discontinuities are two short rims), the raw depth
  // has no boundary to compare: `insufficient` is the right answer then.
  const bool no_depth_edges = a.rgb_to_depth.status == CheckStatus::insufficient &&
                              (g.spec.opaque_objects == 0 ||
                               a.rgb_to_depth.moving_edges < EdgeAlignmentOptions{}.min_points);
  const bool depth_ambiguous =
      a.rgb_to_depth.status == CheckStatus::insufficient && a.rgb_to_depth.ambiguous;
  v->ambiguous = v->ambiguous || depth_ambiguous;
  const bool depth_ok =
      shift_matches(a.rgb_to_depth, depth_dx, depth_dy, tol, "depth", &v->detail) ||
      no_depth_edges || depth_ambiguous;
  return mask_ok && depth_ok;
}

}  // namespace

Verdict judge(const GeneratedFrame& g, const FrameAlignment& a, const Tolerances& t) {
  Verdict v;
  const Injection& e = g.injected;
  const bool flagged = a.status == CheckStatus::flagged;
  v.rms_raised = all_solved_or_flagged(a) && a.depth.status != CheckStatus::insufficient &&
                 a.depth.rms_after_mm > a.depth.rms_before_mm;
  v.detail = std::string(to_string(a.status)) + ": ";
  switch (e.kind) {
    case ErrorKind::kAligned: {
      v.false_alarm = flagged || a.depth.units.finding;
      std::string depth;
      const bool depth_ok = depth_matches(g, a, t, &depth);
      v.detail += depth + "; ";
      // The colour checks too: an offset reported on an aligned frame must read (0, 0) within
      // the tolerance (one between it and the flagging threshold passes as `ok` but is wrong).
      const bool colour_ok = colour_offsets_match(g, a, 0.0, 0.0, 0.0, 0.0, t.px, &v);
      v.recovered = a.status == CheckStatus::ok && depth_ok && colour_ok;
      break;
    }
    case ErrorKind::kRotation:
    case ErrorKind::kTranslation:
    case ErrorKind::kScale: {
      const bool depth_ok = depth_matches(g, a, t, &v.detail);
      // Above the flagging thresholds (plus the tolerance) the frame must be flagged.
      const bool must_flag = depth_error_visible(g, a, t);
      v.recovered = depth_ok && (!must_flag || flagged);
      break;
    }
    case ErrorKind::kUnits: {
      const bool depth_ok = depth_matches(g, a, t, &v.detail);
      v.detail += ", cause " + a.depth.units.cause;
      v.recovered = a.depth.units.finding && flagged &&
                    std::abs(a.depth.units.factor * e.units - 1.0) < 1e-3 && depth_ok;
      break;
    }
    case ErrorKind::kRgbShift:
    case ErrorKind::kMaskShift: {
      const bool rgb = e.kind == ErrorKind::kRgbShift;
      // RGB content moved by (dx, dy): both offsets read (dx, dy). Mask moved: rgb-to-mask
      // reads (-dx, -dy) and rgb-to-depth stays 0.
      const bool colour_ok =
          colour_offsets_match(g, a, rgb ? e.dx_px : -e.dx_px, rgb ? e.dy_px : -e.dy_px,
                               rgb ? e.dx_px : 0.0, rgb ? e.dy_px : 0.0, t.px, &v);
      const bool must_flag =
          std::max(std::abs(e.dx_px), std::abs(e.dy_px)) > AlignmentThresholds{}.px + t.px;
      v.recovered = colour_ok && (!must_flag || flagged);
      break;
    }
  }
  if (!v.recovered || v.false_alarm) {
    for (const auto& r : a.reasons) v.detail += "\n      " + r;
  }
  return v;
}

SweepCase sweep_case(int index, const SceneSpec& base) {
  constexpr int kinds = static_cast<int>(std::size(kErrorKinds));
  SweepCase c;
  c.spec = base;
  c.spec.seed = 1000 + static_cast<std::uint64_t>(index);
  c.spec.layout = (index / kinds) % 2 == 0 ? Layout::kClearGraspReal : Layout::kTransCG;
  c.spec.opaque_objects = 3 - (index / (2 * kinds)) % 4;
  c.injection = random_injection(kErrorKinds[index % kinds], c.spec.seed);
  return c;
}

void RecoveryTable::add(ErrorKind kind, const Verdict& v) {
  auto& c = counts_[kind];
  c.first += v.recovered;
  ++c.second;
  if (kind == ErrorKind::kAligned) {
    ++aligned_;
    false_alarms_ += v.false_alarm;
  }
  rms_raised_ += v.rms_raised;
  ambiguous_ += v.ambiguous;
}

int RecoveryTable::total() const {
  int n = 0;
  for (const auto& [kind, c] : counts_) n += c.second;
  return n;
}

int RecoveryTable::recovered() const {
  int n = 0;
  for (const auto& [kind, c] : counts_) n += c.first;
  return n;
}

std::string RecoveryTable::text() const {
  std::ostringstream s;
  s << "| error kind | recovered / total |\n|---|---|\n";
  for (const auto& [kind, c] : counts_) {
    s << "| " << to_string(kind) << " | " << c.first << " / " << c.second << " |\n";
  }
  s << "| all | " << recovered() << " / " << total() << " |\n";
  s << "\nfalse alarms on aligned frames: " << false_alarms_ << " / " << aligned_ << "\n";
  s << "ok/flagged frames with rms_after > rms_before: " << rms_raised_ << "\n";
  s << "aligned and rgb/mask-shift frames whose rgb-to-depth check reported an ambiguous offset "
       "(insufficient): "
    << ambiguous_ << "\n";
  return s.str();
}

}  // namespace hdc::calib::testing
