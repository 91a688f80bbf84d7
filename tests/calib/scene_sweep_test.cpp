// The alignment checks on generated tabletop frames (scene_generator.h) with every injected error
// kind, both layouts and 0..3 opaque objects: a small sweep with the tolerances (the
// >= 100-frame recovery table comes from bench_alignment_recovery).
#include <gtest/gtest.h>

#include <cmath>
#include <iostream>
#include <limits>

#include "calib/frame_alignment.h"
#include "recovery.h"
#include "scene_generator.h"

namespace hdc::calib {
namespace {

using namespace testing;

// One sweep frame generated and checked, with the judge's verdict.
struct Checked {
  SweepCase c;
  GeneratedFrame g;
  FrameAlignment a;
  Verdict v;
};

Checked check_sweep_case(int index, const SceneSpec& base = {}) {
  Checked k;
  k.c = sweep_case(index, base);
  k.g = generate_frame(k.c.spec, k.c.injection);
  k.a = check_frame(k.g.frame);
  k.v = judge(k.g, k.a);
  return k;
}

// Every error kind once, the layouts alternating (sweep cases 0, 2, 4, 6: ClearGrasp real;
// 8, 10, 12: TransCG; three opaque objects), the bare table in the next test. Kept small: the
// tests also run under ASan; bench_alignment_recovery runs the >= 100-frame sweep.
TEST(CalibSceneSweep, EveryKindRecoveredWithinTolerance) {
  RecoveryTable table;
  for (int i : {0, 8, 2, 10, 4, 12, 6}) {
    const auto [c, g, a, v] = check_sweep_case(i);
    std::cout << g.frame.id << " (" << c.spec.opaque_objects << " opaque): " << v.detail << "\n";
    for (const auto& r : a.reasons) std::cout << "    " << r << "\n";
    EXPECT_TRUE(v.recovered) << g.frame.id << ": " << v.detail;
    EXPECT_FALSE(v.false_alarm) << g.frame.id;
    EXPECT_FALSE(v.rms_raised) << g.frame.id;
    table.add(c.injection.kind, v);
  }
  std::cout << table.text();
}

TEST(CalibSceneSweep, BareTableShowsTiltScaleAndNamesTheUnobserved) {
  SceneSpec spec;
  spec.seed = 77;
  spec.opaque_objects = 0;  // the glass is masked out: the depth check sees one plane
  for (const ErrorKind kind : {ErrorKind::kAligned, ErrorKind::kRotation, ErrorKind::kScale}) {
    Injection e;
    e.kind = kind;
    if (kind == ErrorKind::kRotation) {
      e.rotation_axis = {1.0, 0.2, 0.0};
      e.rotation_deg = 1.5;
    }
    if (kind == ErrorKind::kScale) e.depth_scale = 1.02;
    const GeneratedFrame g = generate_frame(spec, e);
    const FrameAlignment a = check_frame(g.frame);
    const Verdict v = judge(g, a);
    std::cout << to_string(kind) << ": " << v.detail << "\n  " << a.depth.reason << "\n";
    ASSERT_EQ(a.depth.status, CheckStatus::ok) << a.depth.reason;
    if (kind == ErrorKind::kAligned) {
      // (the frame may be insufficient as a whole where its colour checks find no edges)
      EXPECT_NE(a.status, CheckStatus::flagged) << v.detail;
      EXPECT_LT(a.depth.rotation_deg, 0.1);
      EXPECT_LT(a.depth.translation_mm, 1.0);
    } else {
      EXPECT_TRUE(v.recovered) << v.detail;
    }
    EXPECT_FALSE(a.depth.unobserved.empty());
    EXPECT_NE(a.depth.reason.find("unobserved"), std::string::npos) << a.depth.reason;
    EXPECT_NE(a.depth.reason.find("scale"), std::string::npos) << a.depth.reason;
    EXPECT_LE(a.depth.rms_after_mm, a.depth.rms_before_mm);
    EXPECT_EQ(a.status == CheckStatus::flagged, kind != ErrorKind::kAligned) << v.detail;
  }
}

// The two sweep frames whose finest-level rounds alternated between two correspondence sets
// (0.6 mm / 0.3 mm apart) and ended `not_converged`: the two-round step vanishes there, and the
// centre of the cycle is reported, within the tolerances.
TEST(CalibSceneSweep, AlternatingCorrespondenceSetsConvergeToTheCycleCentre) {
  for (int i : {79, 109}) {  // transcg translation (2 opaque), transcg units (bare table)
    const auto [c, g, a, v] = check_sweep_case(i);
    std::cout << g.frame.id << ": " << v.detail << "\n";
    EXPECT_EQ(a.depth.status, CheckStatus::ok) << g.frame.id << ": " << a.depth.reason;
    EXPECT_TRUE(v.recovered) << g.frame.id << ": " << v.detail;
    EXPECT_FALSE(v.rms_raised) << g.frame.id;
  }
}

// transcg/1208/rgb_shift (one opaque box): the colour image shows the box's left side but not its
// top rim or right side against the light table, so the depth edges slide along the left side
// and a checkerboard line happens to meet the top rim 10 px up. The grid minimum lay on the
// window's border in a flat valley ((2.60, -9.56) px was reported, injected (2.80, -2.37)). The
// check now says the offset is ambiguous; the mask check still finds the shift and flags it.
TEST(CalibSceneSweep, RgbToDepthOffsetTheColourImageDoesNotFixIsAmbiguous) {
  const auto [c, g, a, v] = check_sweep_case(208);
  std::cout << g.frame.id << ": " << v.detail << "\n  " << a.rgb_to_depth.reason << "\n";
  EXPECT_EQ(a.rgb_to_depth.status, CheckStatus::insufficient);
  EXPECT_TRUE(a.rgb_to_depth.ambiguous);
  ASSERT_EQ(a.rgb_to_mask.status, CheckStatus::ok) << a.rgb_to_mask.reason;
  EXPECT_NEAR(a.rgb_to_mask.dx_px, g.injected.dx_px, 0.5);
  EXPECT_NEAR(a.rgb_to_mask.dy_px, g.injected.dy_px, 0.5);
  EXPECT_EQ(a.status, CheckStatus::flagged);
  EXPECT_TRUE(v.recovered) << v.detail;
}

// transcg/1246/rotation (1.28 deg, two opaque objects): on the finest level the fit slid along a
// weakly observed scale / normal-offset / rotation combination by 0.02-0.05 deg per round, each
// step moving the residuals by under 0.05 mm, so the motion test called it converged at 1.04 deg.
// Steps that continue the previous one are now a drift, and the rounds go on. On the local plane
// fits the GT normals no longer carry the noise that lifted the rotation about the table's normal
// over unobserved_ratio (8.5e-3 of the largest eigenvalue now): it is named unobserved, and the
// observed part (the table plane's tilt and offset) is what is reported and judged.
TEST(CalibSceneSweep, SlowDriftAlongAWeakDirectionIsNotConvergence) {
  const auto [c, g, a, v] = check_sweep_case(246);
  std::cout << g.frame.id << ": " << v.detail << "\n  " << a.depth.reason << "\n";
  ASSERT_EQ(a.depth.status, CheckStatus::ok) << a.depth.reason;
  EXPECT_TRUE(v.recovered) << v.detail;
  EXPECT_FALSE(v.rms_raised);
  EXPECT_EQ(a.status, CheckStatus::flagged);
}

// cleargrasp-real/1354/units (x1000, two opaque objects): after the units correction the start
// is the optimum; the fit moved 0.009 deg / 0.1 mm and ended with a robust cost 0.05 % above the
// start's over the points matched at both (the solve optimises over its own matches). That was
// rejected as a rise (`not_converged`, "0.34 mm to 0.34 mm"). A cost equal within the noise is no
// rise: the start is reported, and rms_after = rms_before.
TEST(CalibSceneSweep, FitEqualToTheStartWithinNoiseReportsTheStart) {
  const auto [c, g, a, v] = check_sweep_case(354);
  std::cout << g.frame.id << ": " << v.detail << "\n";
  ASSERT_EQ(a.depth.status, CheckStatus::ok) << a.depth.reason;
  EXPECT_TRUE(a.depth.units.finding);
  EXPECT_LE(a.depth.rms_after_mm, a.depth.rms_before_mm);
  EXPECT_LT(a.depth.rotation_deg, 0.1);
  EXPECT_LT(a.depth.translation_mm, 1.0);
  EXPECT_EQ(a.status, CheckStatus::flagged);
  EXPECT_TRUE(v.recovered) << v.detail;
}

// transcg/1430/scale (0.988, one opaque box): the scale is not separable from the offset along
// the table's normal here (5 of 7 parameters observed), and the fit split the -12 mm depth error
// into a 0.9917 scale and 2.93 mm of translation, each under its threshold: the frame passed as
// `ok`. Their joint effect, the depth change along the view ray, is what is judged there.
TEST(CalibSceneSweep, InseparableScaleIsJudgedByTheDepthChangeItMakes) {
  const auto [c, g, a, v] = check_sweep_case(430);
  std::cout << g.frame.id << ": " << v.detail << "\n";
  ASSERT_EQ(a.depth.status, CheckStatus::ok) << a.depth.reason;
  EXPECT_FALSE(a.depth.scale_separable);
  EXPECT_NE(a.depth.reason.find("scale (not separable"), std::string::npos) << a.depth.reason;
  EXPECT_LT(a.depth.depth_change_mm, -8.0);
  EXPECT_EQ(a.status, CheckStatus::flagged);
  EXPECT_TRUE(v.recovered) << v.detail;
}

// cleargrasp-real/1482/mask_shift (one opaque box; the RGB is not shifted, so rgb-to-depth must
// read (0, 0)): the colour image does not show most of the box's back rim, and those rim edges,
// 4-12 px from the nearest texture edge, pulled the Huber solve along the field's slope by
// 0.63 px in y (the sides do not resist a shift along themselves). The basin's solution is now
// polished under a redescending loss, where edges that match nothing exert no pull.
TEST(CalibSceneSweep, UnmatchedEdgesDoNotBiasTheColourOffset) {
  const auto [c, g, a, v] = check_sweep_case(482);
  std::cout << g.frame.id << ": " << v.detail << "\n";
  ASSERT_EQ(a.rgb_to_depth.status, CheckStatus::ok) << a.rgb_to_depth.reason;
  EXPECT_NEAR(a.rgb_to_depth.dx_px, 0.0, 0.5);
  EXPECT_NEAR(a.rgb_to_depth.dy_px, 0.0, 0.5);
  EXPECT_TRUE(v.recovered) << v.detail;
}

// One box or cylinder whose far rim the colour image does not show, a checker line running
// parallel to it a few px off: the sides fix the offset across themselves only, the rim matched
// the line, and no rival basin existed (the true offset leaves the rim unmatched). Reported were
// (-1.34, -2.49) px for transcg/1377/mask_shift (rgb-to-depth must read (0, 0)), (0.14, -11.61)
// not_converged for transcg/1601/mask_shift, and (1.40, -6.81) against (1.93, -1.31) for
// cleargrasp-real/1649/rgb_shift. One straight edge alone fixes that direction: ambiguous; the
// mask check still finds each shift.
TEST(CalibSceneSweep, OffsetFixedByOneStraightRimIsAmbiguous) {
  for (int i : {377, 601, 649}) {
    const auto [c, g, a, v] = check_sweep_case(i);
    std::cout << g.frame.id << ": " << v.detail << "\n  " << a.rgb_to_depth.reason << "\n";
    EXPECT_EQ(a.rgb_to_depth.status, CheckStatus::insufficient) << g.frame.id;
    EXPECT_TRUE(a.rgb_to_depth.ambiguous) << g.frame.id;
    EXPECT_NE(a.rgb_to_depth.reason.find("one straight edge"), std::string::npos)
        << a.rgb_to_depth.reason;
    ASSERT_EQ(a.rgb_to_mask.status, CheckStatus::ok) << a.rgb_to_mask.reason;
    // (flagged where the shift exceeds the 2 px threshold: 1377, 1601; 1649's is 1.93 px)
    EXPECT_TRUE(v.recovered) << g.frame.id << ": " << v.detail;
  }
}

// cleargrasp-real/1647/scale (0.972, one opaque box): the scale is not separable from the offset
// along the table's normal; held at 1, the offset took the table's -17 mm and the box's mismatch
// (a scale is no translation off the plane) went into a 0.18 deg rotation, the raw plane 2.6 mm
// and 0.18 deg off. Solved with the scale free and the offset held instead, the fit is 26 %
// better and exact; that one is kept.
TEST(CalibSceneSweep, InseparableScaleIsSolvedWhereItFitsBetterThanAnOffset) {
  const auto [c, g, a, v] = check_sweep_case(647);
  std::cout << g.frame.id << ": " << v.detail << "\n  " << a.depth.reason << "\n";
  ASSERT_EQ(a.depth.status, CheckStatus::ok) << a.depth.reason;
  EXPECT_FALSE(a.depth.scale_separable);
  EXPECT_NEAR(a.depth.fit_scale, g.injected.depth_scale, 0.002);
  EXPECT_LT(a.depth.rotation_deg, 0.1);
  EXPECT_LE(a.depth.rms_after_mm, a.depth.rms_before_mm);
  EXPECT_EQ(a.status, CheckStatus::flagged);
  EXPECT_TRUE(v.recovered) << v.detail;
  // Without the second model (gain 1: never kept) the offset model's tilt is back.
  AlignmentOptions off;
  off.depth.offset_as_scale_gain = 1.0;
  const FrameAlignment held = check_frame(g.frame, off);
  ASSERT_EQ(held.depth.status, CheckStatus::ok) << held.depth.reason;
  EXPECT_EQ(held.depth.fit_scale, 1.0);
  EXPECT_GT(held.depth.rotation_deg, 0.1);
  EXPECT_FALSE(judge(g, held).recovered);
}

// Two frames whose depth fit the GT's millimetre staircase and the raw noise in the points'
// lever arms biased beyond the tolerances: transcg/2085/aligned (two objects; scale 0.9983 and
// 1.4 mm read on an aligned frame) and transcg/2046/scale (one object; 1.0252 for 1.0285). With
// the local plane fits (calib/local_planes.h) both are within tolerance; without, both miss.
TEST(CalibSceneSweep, LocalPlanesRemoveTheQuantisationAndNoiseBias) {
  for (int i : {1085, 1046}) {
    const auto [c, g, a, v] = check_sweep_case(i);
    std::cout << g.frame.id << ": " << v.detail << "\n  " << a.depth.reason << "\n";
    ASSERT_EQ(a.depth.status, CheckStatus::ok) << g.frame.id << ": " << a.depth.reason;
    EXPECT_TRUE(v.recovered) << g.frame.id << ": " << v.detail;
    EXPECT_FALSE(v.false_alarm) << g.frame.id;
    AlignmentOptions off;
    off.depth.plane_radius_px = 0;
    EXPECT_FALSE(judge(g, check_frame(g.frame, off)).recovered) << g.frame.id;
  }
}

// Rounds that settle above a pose they passed: transcg/1893/units (bare table, x0.25, without
// the local planes: 0.617 mm at the start, 0.613 mm two rounds in, 0.622 mm at the end) and
// transcg/1207/units (x4, one object). Both were `not_converged` ("the fit raised the robust
// RMS"); the lowest-cost round pose is reported now, and it is the injected one.
TEST(CalibSceneSweep, RoundsThatSettleAboveAVisitedPoseReportTheLowerOne) {
  for (int i : {893, 207}) {
    const auto [c, g, a, v] = check_sweep_case(i);
    AlignmentOptions options;
    if (i == 893) options.depth.plane_radius_px = 0;
    const FrameAlignment b = i == 893 ? check_frame(g.frame, options) : a;
    const Verdict w = judge(g, b);
    std::cout << g.frame.id << ": " << w.detail << "\n  " << b.depth.reason << "\n";
    ASSERT_EQ(b.depth.status, CheckStatus::ok) << g.frame.id << ": " << b.depth.reason;
    EXPECT_LE(b.depth.rms_after_mm, b.depth.rms_before_mm) << g.frame.id;
    EXPECT_TRUE(w.recovered) << g.frame.id << ": " << w.detail;
  }
}

// transcg/2702 (a 0.8 deg rotation, two objects): the scale was solved in early rounds, drifted
// to x1.035 with 24 mm of translation, and was then held there once the fit found it not
// separable (robust RMS 1.16 mm; flagged, but with the wrong figures). The fit with the scale
// held at 1 throughout fits far better and is reported; cleargrasp-real/2374 (a pure 8.9 mm
// translation, one object) read x1.020 and 1.4 deg the same way.
TEST(CalibSceneSweep, ScaleHeldWhereTheFitEndedIsRefittedAtOne) {
  for (int i : {1702, 1374}) {
    const auto [c, g, a, v] = check_sweep_case(i);
    std::cout << g.frame.id << ": " << v.detail << "\n  " << a.depth.reason << "\n";
    ASSERT_EQ(a.depth.status, CheckStatus::ok) << a.depth.reason;
    EXPECT_FALSE(a.depth.scale_separable);
    EXPECT_EQ(a.depth.fit_scale, 1.0);
    EXPECT_NE(a.depth.reason.find("scale (not separable"), std::string::npos) << a.depth.reason;
    EXPECT_LT(a.depth.rms_after_mm, 0.5);
    EXPECT_TRUE(v.recovered) << g.frame.id << ": " << v.detail;
  }
}

// transcg/1120 (a pure 1.88 deg rotation, three objects): the first fit ended with the scale not
// separable and drifted to x0.972, traded for 22.6 mm of translation (robust RMS 0.44 mm); the
// fit with the scale held at 1 from identity settled in another basin (1.98 mm), so the drifted
// figures were reported and a spurious "depth scale 0.9723" finding with them. Solved from the
// first fit's pose with the drifted scale traded for its offset, the held fit finds the rotation
// alone at 0.18 mm.
TEST(CalibSceneSweep, HeldScaleRefitStartsFromTheFirstFitsPose) {
  const auto [c, g, a, v] = check_sweep_case(120);
  std::cout << g.frame.id << ": " << v.detail << "\n  " << a.depth.reason << "\n";
  ASSERT_EQ(a.depth.status, CheckStatus::ok) << a.depth.reason;
  EXPECT_EQ(a.depth.fit_scale, 1.0);
  EXPECT_LT(a.depth.translation_mm, 1.0);
  EXPECT_NEAR(a.depth.rotation_deg, c.injection.rotation_deg, 0.1);
  EXPECT_LT(a.depth.rms_after_mm, 0.3);
  for (const auto& r : a.reasons) EXPECT_EQ(r.find("depth scale"), std::string::npos) << r;
  EXPECT_TRUE(v.recovered) << v.detail;
}

// transcg/1175 seen from nearly straight above (aligned): the fit moved 0.002 deg and 0.07 mm
// and its cost over the comparison points rose 0.4 % (0.22 mm either way), which the old 0.1 %
// tolerance took for a rise and reported as `not_converged`. Equal within 0.5 %: the start is
// reported, `ok`.
TEST(CalibSceneSweep, CostEqualWithinItsScatterIsNoRise) {
  SceneSpec steep;
  steep.min_elevation_deg = 70.0;
  steep.max_elevation_deg = 88.0;
  const auto [c, g, a, v] = check_sweep_case(175, steep);
  std::cout << g.frame.id << ": " << v.detail << "\n  " << a.depth.reason << "\n";
  EXPECT_EQ(a.depth.status, CheckStatus::ok) << a.depth.reason;
  EXPECT_LE(a.depth.rms_after_mm, a.depth.rms_before_mm);
  EXPECT_EQ(a.status, CheckStatus::ok);
  EXPECT_TRUE(v.recovered) << v.detail;
}

// transcg/1875 (one box): its only depth discontinuities are the top face's two far rims, and on
// one of them the colour edge lies a pixel off the depth step (the box side there is seen at a
// grazing angle: it shows in colour, but its depth is the table's). The fit then read
// (-0.66, -0.46) px on an aligned frame. Leaving out either rim moves the offset by more than a
// pixel: the jackknife's standard error says the offset is not known to 0.5 px.
TEST(CalibSceneSweep, RgbToDepthOffsetOnRimsThatDisagreeIsUnknown) {
  const auto [c, g, a, v] = check_sweep_case(875);
  std::cout << g.frame.id << ": " << v.detail << "\n  " << a.rgb_to_depth.reason << "\n";
  EXPECT_EQ(a.rgb_to_depth.status, CheckStatus::insufficient);
  EXPECT_TRUE(a.rgb_to_depth.ambiguous);
  EXPECT_GT(a.rgb_to_depth.offset_error_px, EdgeAlignmentOptions{}.max_offset_error_px);
  EXPECT_EQ(a.status, CheckStatus::ok);  // the mask check still gives the colour figure
  EXPECT_TRUE(v.recovered) << v.detail;
  AlignmentOptions off;
  off.edges.max_offset_error_px = std::numeric_limits<double>::infinity();
  const FrameAlignment b = check_frame(g.frame, off);
  EXPECT_EQ(b.rgb_to_depth.status, CheckStatus::ok);
  EXPECT_GT(std::abs(b.rgb_to_depth.dx_px), 0.5);
  EXPECT_FALSE(judge(g, b).recovered);
}

// cleargrasp-real/2098 (one small box): fewer depth edge points than the colour check needs.
// `insufficient` is the right answer there, as on a frame with no opaque object at all.
TEST(CalibSceneSweep, TooFewDepthEdgesIsInsufficient) {
  const auto [c, g, a, v] = check_sweep_case(1098);
  std::cout << g.frame.id << ": " << v.detail << "\n  " << a.rgb_to_depth.reason << "\n";
  ASSERT_GT(c.spec.opaque_objects, 0);
  EXPECT_EQ(a.rgb_to_depth.status, CheckStatus::insufficient);
  EXPECT_LT(a.rgb_to_depth.moving_edges, EdgeAlignmentOptions{}.min_points);
  EXPECT_EQ(a.rgb_to_mask.status, CheckStatus::ok) << a.rgb_to_mask.reason;
  EXPECT_TRUE(v.recovered) << v.detail;
}

// Another image size is another sensor mode with square pixels (the generator once stretched
// the 1280x720 intrinsics to 640x480, and the intrinsics check rightly flagged every frame).
TEST(CalibSceneSweep, OtherImageSizesKeepSquarePixels) {
  for (int i : {0, 7}) {
    SceneSpec vga;
    vga.width = 640;
    vga.height = 480;
    const SweepCase c = sweep_case(i, vga);
    const GeneratedFrame g = generate_frame(c.spec, c.injection);
    EXPECT_DOUBLE_EQ(g.frame.intrinsics.fx / g.frame.intrinsics.fy, i == 0 ? 1.0 : 927.17 / 927.37);
    EXPECT_NEAR(g.frame.intrinsics.cx, 319.5, 10.0);  // TransCG's is 12 px off at 1280
    EXPECT_NEAR(g.frame.intrinsics.cy, 239.5, 10.0);
    const FrameAlignment a = check_frame(g.frame);
    const Verdict v = judge(g, a);
    std::cout << g.frame.id << ": " << v.detail << "\n";
    EXPECT_TRUE(a.intrinsics.empty()) << g.frame.id;
    EXPECT_FALSE(v.false_alarm) << g.frame.id;
    EXPECT_TRUE(v.recovered) << g.frame.id << ": " << v.detail;
  }
}

// A camera looking nearly straight down (elevation 70-88 deg): the RGB-to-depth offset's
// basin-wide solve (Huber) crept in sub-pixel steps to its iteration limit on frame 1005, which
// made the frame `not_converged`; the polish from where it stopped converges and recovers the
// (0.82, 1.38) px shift.
TEST(CalibSceneSweep, ColourOffsetSolveThatCreepsIsPolishedFromWhereItStopped) {
  SceneSpec steep;
  steep.min_elevation_deg = 70.0;
  steep.max_elevation_deg = 88.0;
  const auto [c, g, a, v] = check_sweep_case(5, steep);
  std::cout << g.frame.id << ": " << v.detail << "\n";
  EXPECT_EQ(a.rgb_to_depth.status, CheckStatus::ok) << a.rgb_to_depth.reason;
  EXPECT_TRUE(v.recovered) << v.detail;
}

// Three small objects and a motion wider than their sides: cleargrasp-real/1954 (25.7 mm
// translation) and transcg/1288 (2.68 deg rotation, mostly about the table normal). The first
// fit matched no side (its sample wants raw and GT alike at the same pixel, and a projected side
// point lands on the table beside the side), solved the plane only and named the in-plane
// motion unobserved: 6.4 mm for 25.7 mm, 0.97 deg for 2.68 deg. The second fit (reach-sampled,
// closest points, then the first fit's rules where the pixels land) solves the whole motion.
// transcg/2086 (1.89 deg rotation, two objects): the second fit's 1.901 deg fits the first fit's
// own points a little worse than the first fit (0.17 -> 0.18 mm) while agreeing with it in what
// it observed (0.13 mm); a guard on the cost rise alone kept the partial first fit.
TEST(CalibSceneSweep, InPlaneMotionWiderThanTheObjectsSidesIsSolved) {
  for (int i : {954, 288, 1086}) {
    const auto [c, g, a, v] = check_sweep_case(i);
    std::cout << g.frame.id << ": " << v.detail << "\n  " << a.depth.reason << "\n";
    ASSERT_EQ(a.depth.status, CheckStatus::ok) << a.depth.reason;
    EXPECT_TRUE(a.depth.unobserved.empty()) << a.depth.reason;
    EXPECT_EQ(a.depth.second_fit, "taken");
    EXPECT_LE(a.depth.rms_after_mm, a.depth.rms_before_mm);
    EXPECT_TRUE(v.recovered) << v.detail;
  }
  // Without the second fit the in-plane part of 1954's translation is unobserved.
  const auto [c, g, a, v] = check_sweep_case(954);
  AlignmentOptions first_only;
  first_only.depth.second_fit_reach_m = 0.0;
  const FrameAlignment one = check_frame(g.frame, first_only);
  ASSERT_EQ(one.depth.status, CheckStatus::ok) << one.depth.reason;
  EXPECT_FALSE(one.depth.unobserved.empty());
  EXPECT_LT(one.depth.translation_mm, 0.5 * c.injection.translation_m.norm() * 1000.0);
}

// The second fit's guard: its result is not taken where it contradicts what the first fit
// observed. cleargrasp-real/1464 (18.7 mm translation, two objects): the reach sample there
// admits enough mismatched points to pull the fit to 15.4 deg and 151 mm (plane tilt off by
// 0.38 deg); that moves the first fit's points by 83 mm RMS within the directions they observe
// and raises their robust RMS from 2.50 to 4.04 mm. Without the guard that fit was reported.
TEST(CalibSceneSweep, SecondFitThatContradictsTheFirstIsNotTaken) {
  const auto [c, g, a, v] = check_sweep_case(464);
  std::cout << g.frame.id << ": " << v.detail << "\n";
  ASSERT_EQ(a.depth.status, CheckStatus::ok) << a.depth.reason;
  EXPECT_EQ(a.depth.second_fit.rfind("not taken: moves what the first fit observed", 0), 0u)
      << a.depth.second_fit;
  EXPECT_LT(a.depth.rotation_deg, 1.0);
  EXPECT_LE(a.depth.rms_after_mm, a.depth.rms_before_mm);
  EXPECT_TRUE(v.recovered) << v.detail;
}

}  // namespace
}  // namespace hdc::calib
