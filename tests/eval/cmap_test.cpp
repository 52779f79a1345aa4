// Hand-made sequences with known C-mAP answers (MapTracker's protocol,
// eval/consistency/cmap.h): identity switches, lost and regained tracks,
// ground truth warped across the range edge.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "core/error.h"
#include "eval/consistency/cmap.h"
#include "eval/consistency/frame_masks.h"
#include "eval/consistency/instance_raster.h"
#include "eval/consistency/track_ids.h"
#include "eval/frame_sequence.h"
#include "test_paths.h"

namespace dtcl::eval {
namespace {

constexpr int kDivider = 0, kPed = 1;

// A pose translated by (x, y) in the global frame, no rotation.
FramePose at(double x, double y) {
  FramePose p;
  p.translation = {x, y, 0.0};
  return p;
}

// A pose rotated by yaw (radians) about z and translated.
FramePose rotated(double yaw, double x, double y) {
  FramePose p;
  const double c = std::cos(yaw), s = std::sin(yaw);
  p.rotation = {c, -s, 0, s, c, 0, 0, 0, 1};
  p.translation = {x, y, 0.0};
  return p;
}

Polyline hline(double x0, double x1, double y) { return {{x0, y}, {x1, y}}; }

CmapSample frame(const std::string& scene, int i, FramePose pose, std::vector<MapInstance> gts,
                 std::vector<ScoredInstance> preds, std::vector<int64_t> ids = {}) {
  CmapSample s;
  s.token = scene + "_" + std::to_string(i);
  s.frame.scene = scene;
  s.frame.pose = pose;
  s.gts = std::move(gts);
  s.preds = std::move(preds);
  s.pred_track_ids = std::move(ids);
  return s;
}

CmapOptions one_thread() {
  CmapOptions o;
  o.num_threads = 1;
  return o;
}

TEST(FrameSequence, Prev2CurrMovesPointsIntoTheCurrentFrame) {
  // The ego moves 5 m along global x: a static point 5 m ahead is at 0.
  const Mat4 m = prev2curr(at(0, 0), at(5, 0));
  EXPECT_DOUBLE_EQ(m[3], -5.0);
  EXPECT_DOUBLE_EQ(m[0], 1.0);
  // Rotated frames: a point's global position is preserved.
  const FramePose a = rotated(0.3, 1.0, 2.0), b = rotated(-0.4, 4.0, -1.0);
  const Mat4 r = prev2curr(a, b);
  const double px = 3.0, py = -2.0;  // in a
  const double gx = std::cos(0.3) * px - std::sin(0.3) * py + 1.0;
  const double gy = std::sin(0.3) * px + std::cos(0.3) * py + 2.0;
  const double qx = r[0] * px + r[1] * py + r[3], qy = r[4] * px + r[5] * py + r[7];
  EXPECT_NEAR(std::cos(-0.4) * qx - std::sin(-0.4) * qy + 4.0, gx, 1e-12);
  EXPECT_NEAR(std::sin(-0.4) * qx + std::cos(-0.4) * qy - 1.0, gy, 1e-12);
}

TEST(FrameSequence, ScenesAreSortedByNameFramesKeepInputOrder) {
  std::vector<SequenceFrame> f(5);
  f[0].scene = "scene-0100";
  f[1].scene = "scene-0002";
  f[2].scene = "scene-0100";
  f[3].scene = "scene-0002";
  f[4].scene = "scene-0100";
  const auto g = group_by_scene(f);
  ASSERT_EQ(g.size(), 2u);
  EXPECT_EQ(g[0], (std::vector<size_t>{1, 3}));
  EXPECT_EQ(g[1], (std::vector<size_t>{0, 2, 4}));
}

// The reference: MapTracker's draw_polylines on a full canvas (cv2 is
// OpenCV: cv::polylines, thickness 3, then the 7 x 7 elliptic dilation of
// masks under 20 pixels).
cv::Mat full_canvas_line(const Polyline& pts, const RasterGrid& g) {
  cv::Mat canvas = cv::Mat::zeros(g.height, g.width, CV_8U);
  std::vector<cv::Point> ip;
  for (const Point2& p : pts) ip.emplace_back(static_cast<int>(p.x), static_cast<int>(p.y));
  cv::polylines(canvas, std::vector<std::vector<cv::Point>>{ip}, false, cv::Scalar(1), g.thickness);
  if (cv::countNonZero(canvas) < 20) {
    cv::Mat d;
    cv::dilate(canvas, d, cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(7, 7)));
    canvas = d;
  }
  return canvas;
}

cv::Mat uncrop(const InstanceMask& m, const RasterGrid& g) {
  cv::Mat canvas = cv::Mat::zeros(g.height, g.width, CV_8U);
  for (int y = 0; y < m.h; ++y)
    for (int x = 0; x < m.w; ++x)
      canvas.at<uint8_t>(m.y0 + y, m.x0 + x) = m.px[static_cast<size_t>(y * m.w + x)];
  return canvas;
}

TEST(InstanceRaster, CroppedMasksEqualFullCanvasDrawing) {
  RasterGrid g;
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> ux(-20.0, 220.0), uy(-20.0, 120.0), step(-6.0, 6.0);
  int dilated = 0, outside = 0;
  for (int trial = 0; trial < 400; ++trial) {
    Polyline line;
    Point2 p{ux(rng), uy(rng)};
    const int n = 2 + trial % 6;
    for (int k = 0; k < n; ++k) {
      line.push_back(p);
      const double s = trial % 3 == 0 ? 0.3 : 8.0;  // some tiny lines get dilated
      p = {p.x + step(rng) * s, p.y + step(rng) * s};
    }
    const cv::Mat ref = full_canvas_line(line, g);
    const InstanceMask m = draw_line_mask(line, g);
    ASSERT_EQ(m.area, cv::countNonZero(ref)) << "trial " << trial;
    if (m.area == 0) {
      ++outside;
      continue;
    }
    const cv::Mat got = uncrop(m, g);
    ASSERT_EQ(cv::countNonZero(got != ref), 0) << "trial " << trial;
    dilated += m.area > 0 && m.area < 60 ? 1 : 0;
  }
  EXPECT_GT(dilated, 10);  // the small-mask path was exercised
  EXPECT_GT(outside, 0);   // and lines entirely off the canvas
}

TEST(InstanceRaster, IouOfMasks) {
  RasterGrid g;
  const InstanceMask a = draw_line_mask({{10, 50}, {60, 50}}, g);
  const InstanceMask b = draw_line_mask({{35, 50}, {85, 50}}, g);
  EXPECT_DOUBLE_EQ(mask_iou(a, a), 1.0);
  const cv::Mat fa = uncrop(a, g), fb = uncrop(b, g);
  const double inter = cv::countNonZero(fa & fb), uni = cv::countNonZero(fa | fb);
  EXPECT_DOUBLE_EQ(mask_iou(a, b), inter / uni);
  EXPECT_EQ(mask_iou(a, draw_line_mask({{10, 90}, {60, 90}}, g)), 0.0);
}

TEST(InstanceRaster, PolygonFillsItsInteriorAndTruncatesVertices) {
  RasterGrid g;
  // Vertices truncate to (10,10)-(19,10)-(19,19)-(10,19): 10 x 10 pixels.
  const InstanceMask sq =
      draw_polygon_mask({{10.9, 10.9}, {19.5, 10.2}, {19.9, 19.9}, {10.1, 19.0}}, g);
  EXPECT_EQ(sq.area, 100);
  EXPECT_EQ(sq.x0, 10);
  EXPECT_EQ(sq.y0, 10);
}

TEST(TrackIds, GtWarpedAcrossTheRangeEdgeIsPressedOntoIt) {
  // MapTracker frame: x in [-30, 30]. The ego moves 5 m forward (+x) per
  // frame. Frame 0: a short divider at x in [-29.5, -28]; warped into
  // frame 1 it lies at [-34.5, -33], outside, and is clipped onto the edge
  // x = -30 (a dot, dilated). Frame 1's new divider starting at the edge is
  // matched to it: one GT track, as MapTracker's clip makes it.
  TrackOptions opt;
  opt.polygon = {false};
  const std::vector<FramePose> poses{at(0, 0), at(5, 0)};
  std::vector<ClassLines> frames{{{hline(-29.5, -28.0, 0.0)}}, {{hline(-30.0, -26.0, 0.0)}}};
  SceneTracks t = gt_track_ids(frames, poses, opt);
  EXPECT_EQ(t.num_tracks[0], 1);
  EXPECT_EQ(t.ids[1][0][0], 0);
  // Without the ego motion nothing leaves the range; the same lines then
  // do not overlap ([-29.5, -28] vs [-30, -26] do, so move frame 1's line
  // away to [-20, -16]): two tracks.
  frames[1][0][0] = hline(-20.0, -16.0, 0.0);
  t = gt_track_ids(frames, {at(0, 0), at(0, 0)}, opt);
  EXPECT_EQ(t.num_tracks[0], 2);
  // A static world line seen from a moving ego stays one track: frame 0 at
  // [0, 10], frame 1 (ego +5 m) at [-5, 5].
  frames = {{{hline(0.0, 10.0, 3.0)}}, {{hline(-5.0, 5.0, 3.0)}}};
  t = gt_track_ids(frames, poses, opt);
  EXPECT_EQ(t.num_tracks[0], 1);
  // ... and two tracks if the ego motion were ignored (no overlap: [0, 10]
  // vs [-5, 5] overlap, so shift the second further).
  frames = {{{hline(0.0, 10.0, 3.0)}}, {{hline(-15.0, -5.5, 3.0)}}};
  t = gt_track_ids(frames, {at(0, 0), at(0, 0)}, opt);
  EXPECT_EQ(t.num_tracks[0], 2);
  t = gt_track_ids(frames, {at(0, 0), at(15, 0)}, opt);
  EXPECT_EQ(t.num_tracks[0], 1);
}

// One static divider seen over `n` frames by a static ego; predictions on
// it with score 0.9 (offset 0.1 m) in the frames where `present`.
std::vector<CmapSample> static_scene(int n, const std::vector<bool>& present,
                                     const std::vector<int64_t>& ids) {
  std::vector<CmapSample> s;
  for (int i = 0; i < n; ++i) {
    std::vector<ScoredInstance> preds;
    std::vector<int64_t> id;
    if (present[static_cast<size_t>(i)]) {
      preds.push_back({kDivider, 0.9, hline(-10.0, 10.0, 2.1)});
      if (!ids.empty()) id.push_back(ids[static_cast<size_t>(i)]);
    }
    s.push_back(frame("scene-a", i, at(0, 0), {{kDivider, hline(-10.0, 10.0, 2.0)}}, preds, id));
  }
  return s;
}

TEST(Cmap, PerfectTrackScoresOne) {
  const auto s = static_scene(4, {true, true, true, true}, {7, 7, 7, 7});
  const CmapResult r = evaluate_cmap(s, one_thread());
  for (double ap : r.ap[kDivider]) EXPECT_DOUBLE_EQ(ap, 1.0);
  EXPECT_EQ(r.num_gt_tracks[kDivider], 1);
  EXPECT_EQ(r.num_pred_tracks[kDivider], 1);
  EXPECT_TRUE(r.given_identities);
  // Classes without GT score 0 and count in the mean (3 classes).
  EXPECT_DOUBLE_EQ(r.cmap, 1.0 / 3.0);
}

TEST(Cmap, OneFrameIdentitySwitchCostsExactlyOneTp) {
  // Identities 0, 0, 1, 0: frame 2's prediction matches the GT track that
  // track 0 owns -> FP. In score order (ties: frame order) TP, TP, FP, TP:
  // recall .25 .5 .5 .75, precision 1 1 2/3 3/4 -> AP = .25 + .25 + .25 * .75.
  const auto s = static_scene(4, {true, true, true, true}, {0, 0, 1, 0});
  CmapResult r = evaluate_cmap(s, one_thread());
  for (size_t t = 0; t < 3; ++t) {
    EXPECT_DOUBLE_EQ(r.ap[kDivider][t], 0.6875);
    EXPECT_EQ(r.inconsistent[kDivider][t], 1);
  }
  CmapOptions plain = one_thread();
  plain.consistency = false;
  r = evaluate_cmap(s, plain);
  EXPECT_DOUBLE_EQ(r.ap[kDivider][0], 1.0);
}

TEST(Cmap, PermanentSwitchCostsEveryLaterFrame) {
  // 0, 0, 1, 1: track 1 never owns the GT track -> frames 2 and 3 are FPs:
  // TP TP FP FP -> AP = .25 + .25 = .5.
  const auto s = static_scene(4, {true, true, true, true}, {0, 0, 1, 1});
  const CmapResult r = evaluate_cmap(s, one_thread());
  EXPECT_DOUBLE_EQ(r.ap[kDivider][0], 0.5);
  EXPECT_EQ(r.inconsistent[kDivider][0], 2);
}

TEST(Cmap, BuiltTracksRelinkWithinFiveFramesOnly) {
  // No identities: tracks are built over the last 5 frames. Present in
  // frames 0-1, lost for 4 frames, back at frame 6: frame 1 is still in
  // the history of frame 6 -> same track, all TPs.
  std::vector<bool> p(8, false);
  p[0] = p[1] = p[6] = p[7] = true;
  CmapResult r = evaluate_cmap(static_scene(8, p, {}), one_thread());
  EXPECT_FALSE(r.given_identities);
  EXPECT_EQ(r.num_pred_tracks[kDivider], 1);
  EXPECT_EQ(r.inconsistent[kDivider][0], 0);
  // 4 TPs of 8 GT: recall .5 at precision 1.
  EXPECT_DOUBLE_EQ(r.ap[kDivider][0], 0.5);
  // Lost for 5 frames (back at frame 7): a new track, whose predictions on
  // the GT track owned by the first are FPs.
  std::vector<bool> q(9, false);
  q[0] = q[1] = q[7] = q[8] = true;
  r = evaluate_cmap(static_scene(9, q, {}), one_thread());
  EXPECT_EQ(r.num_pred_tracks[kDivider], 2);
  EXPECT_EQ(r.inconsistent[kDivider][0], 2);
  EXPECT_DOUBLE_EQ(r.ap[kDivider][0], 2.0 / 9.0);
}

TEST(Cmap, ScoreThresholdAppliesOnlyWhenTracksAreBuilt) {
  auto s = static_scene(2, {true, true}, {});
  for (CmapSample& x : s) x.preds[0].score = 0.4;  // not > 0.4
  CmapResult r = evaluate_cmap(s, one_thread());
  EXPECT_EQ(r.num_preds[kDivider], 0);
  EXPECT_EQ(r.ap[kDivider][0], 0.0);
  s[0].pred_track_ids = {3};
  s[1].pred_track_ids = {3};
  r = evaluate_cmap(s, one_thread());
  EXPECT_EQ(r.num_preds[kDivider], 2);
  EXPECT_DOUBLE_EQ(r.ap[kDivider][0], 1.0);
}

TEST(Cmap, FramesWithoutGtContributeNoPredictions) {
  // calculate_cmap's _evaluate_single returns nothing when a frame has no
  // GT of the class: a prediction there is not an FP.
  auto s = static_scene(2, {true, true}, {1, 1});
  s.push_back(frame("scene-a", 2, at(0, 0), {}, {{kDivider, 0.95, hline(0, 5, 9)}}, {2}));
  const CmapResult r = evaluate_cmap(s, one_thread());
  EXPECT_DOUBLE_EQ(r.ap[kDivider][0], 1.0);
  EXPECT_EQ(r.num_preds[kDivider], 3);
}

TEST(Cmap, ThresholdsSeparateByChamferDistance) {
  // The prediction is 0.7 m off: FP at 0.5 m, TP at 1.0 and 1.5 m.
  std::vector<CmapSample> s{frame("s", 0, at(0, 0), {{kDivider, hline(-10, 10, 0)}},
                                  {{kDivider, 0.9, hline(-10, 10, 0.7)}}, {0})};
  const CmapResult r = evaluate_cmap(s, one_thread());
  EXPECT_EQ(r.ap[kDivider][0], 0.0);
  EXPECT_DOUBLE_EQ(r.ap[kDivider][1], 1.0);
  EXPECT_DOUBLE_EQ(r.ap[kDivider][2], 1.0);
  EXPECT_NEAR(r.ap_mean[kDivider], 2.0 / 3.0, 1e-15);
}

TEST(Cmap, ScenesAreIndependent) {
  // Two scenes whose tracks both carry identity 0 and whose GT tracks both
  // get id 0: no cross-scene ownership.
  auto a = static_scene(2, {true, true}, {0, 0});
  auto b = static_scene(2, {true, true}, {0, 0});
  for (CmapSample& x : b) x.frame.scene = "scene-b";
  a.insert(a.end(), b.begin(), b.end());
  const CmapResult r = evaluate_cmap(a, one_thread());
  EXPECT_EQ(r.num_scenes, 2);
  EXPECT_DOUBLE_EQ(r.ap[kDivider][0], 1.0);
  CmapOptions mt;
  mt.num_threads = 2;
  EXPECT_EQ(evaluate_cmap(a, mt).ap, r.ap);
}

TEST(Cmap, PedCrossingsTrackAsPolygons) {
  // A crossing (closed ring) seen from an ego that moves 2 m per frame:
  // one GT track; predictions identical to it, identities built -> AP 1.
  const Polyline ring{{0, -3}, {4, -3}, {4, 3}, {0, 3}, {0, -3}};
  std::vector<CmapSample> s;
  for (int i = 0; i < 3; ++i) {
    Polyline r = ring;
    for (Point2& p : r) p.x -= 2.0 * i;
    s.push_back(frame("s", i, at(2.0 * i, 0), {{kPed, r}}, {{kPed, 0.8, r}}));
  }
  const CmapResult r = evaluate_cmap(s, one_thread());
  EXPECT_EQ(r.num_gt_tracks[kPed], 1);
  EXPECT_EQ(r.num_pred_tracks[kPed], 1);
  EXPECT_DOUBLE_EQ(r.ap[kPed][0], 1.0);
}

TEST(Cmap, BadInputIsNamed) {
  auto s = static_scene(2, {true, true}, {0, 0});
  s[1].pred_track_ids.clear();
  DTCL_EXPECT_THROW_WITH(evaluate_cmap(s, one_thread()),
                         "results: track identities are given for 1 of the 2 samples with "
                         "predictions; give them for all or none");
  s[1].pred_track_ids = {1, 2};
  DTCL_EXPECT_THROW_WITH(evaluate_cmap(s, one_thread()),
                         "scene-a_1: has 2 track identities for 1 predictions; expected one "
                         "per prediction");
}

}  // namespace
}  // namespace dtcl::eval
