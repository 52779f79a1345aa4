#include "data/map/aux_seg_targets.h"

#include <cmath>
#include <limits>
#include <opencv2/imgproc.hpp>

namespace dtcl::data::map {
namespace {

bool drawable(const MapInstance& inst, int num_classes) {
  return inst.points.size() >= 2 && inst.label >= 0 && inst.label < num_classes;
}

void draw_open_polyline(uint8_t* plane, int h, int w, const std::vector<cv::Point>& pts,
                        int thickness) {
  if (pts.empty()) return;  // every point behind the camera: nothing to draw
  cv::Mat m(h, w, CV_8UC1, plane);
  const std::vector<std::vector<cv::Point>> polys{pts};
  cv::polylines(m, polys, false, cv::Scalar(1), thickness);
}

}  // namespace

int numpy_int32(double v) {
  // x86's cvttsd2si, which numpy's cast compiles to: out of range → INT32_MIN.
  if (!(v > -2147483649.0 && v < 2147483648.0)) return std::numeric_limits<int32_t>::min();
  return static_cast<int>(v);
}

std::array<int, 2> bev_seg_pixel(const Point2& p, const BevSegSpec& spec) {
  const Range2d& r = spec.range;
  // MapTRv2: shapely affinity.scale about the origin, then a translation by
  // half the canvas — the same two roundings, in that order.
  const double sx = static_cast<double>(spec.width) / r.width();
  const double sy = static_cast<double>(spec.height) / r.height();
  const double cx = 0.5 * (r.xmin + r.xmax), cy = 0.5 * (r.ymin + r.ymax);
  const double col = sx * (p.x - cx) + spec.width / 2.0;
  const double row = sy * (p.y - cy) + spec.height / 2.0;
  return {numpy_int32(col), numpy_int32(row)};
}

std::vector<uint8_t> bev_seg_mask(const std::vector<MapInstance>& gt, const BevSegSpec& spec) {
  const size_t hw = static_cast<size_t>(spec.height) * static_cast<size_t>(spec.width);
  std::vector<uint8_t> out(static_cast<size_t>(spec.num_classes) * hw, 0);
  for (const MapInstance& inst : gt) {
    if (!drawable(inst, spec.num_classes)) continue;
    std::vector<cv::Point> pts;
    pts.reserve(inst.points.size());
    for (const Point2& p : inst.points) {
      const auto px = bev_seg_pixel(p, spec);
      pts.emplace_back(px[0], px[1]);
    }
    draw_open_polyline(out.data() + static_cast<size_t>(inst.label) * hw, spec.height, spec.width,
                       pts, spec.thickness);
  }
  return out;
}

std::vector<uint8_t> pv_seg_mask(const std::vector<MapInstance>& gt,
                                 const Eigen::Matrix4d& model2img, const PvSegSpec& spec) {
  const size_t hw = static_cast<size_t>(spec.feat_h) * static_cast<size_t>(spec.feat_w);
  std::vector<uint8_t> out(static_cast<size_t>(spec.num_classes) * hw, 0);
  // lidar2feat = diag(1/ds, 1/ds, 1, 1) · lidar2img (a power-of-two scale
  // for ds = 32: exact).
  Eigen::Matrix4d m = model2img;
  m.row(0) /= spec.down_sample;
  m.row(1) /= spec.down_sample;
  for (const MapInstance& inst : gt) {
    if (!drawable(inst, spec.num_classes)) continue;
    const Polyline line = resample_by_arc_length(inst.points, spec.num_samples);
    std::vector<cv::Point> pts;
    pts.reserve(line.size());
    for (const Point2& p : line) {
      const Eigen::Vector4d q = m * Eigen::Vector4d(p.x, p.y, spec.z, 1.0);
      if (!(q[2] > 0)) continue;  // MapTRv2 perspective(): keep depth > 0 only
      const double d = q[2] + 1e-7;
      pts.emplace_back(numpy_int32(q[0] / d), numpy_int32(q[1] / d));
    }
    draw_open_polyline(out.data() + static_cast<size_t>(inst.label) * hw, spec.feat_h, spec.feat_w,
                       pts, spec.thickness);
  }
  return out;
}

}  // namespace dtcl::data::map
