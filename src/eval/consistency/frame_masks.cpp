#include "eval/consistency/frame_masks.h"

#include <algorithm>

#include "core/assignment/linear_assignment.h"

namespace dtcl::eval {
namespace {

// Every line of `f` as a mask: `to_canvas` maps a normalised point to canvas
// pixels, polygon[c] says whether class c is drawn filled.
template <class ToCanvas>
ClassMasks draw_frame(const NormalizedFrame& f, const RasterGrid& g,
                      const std::vector<bool>& polygon, ToCanvas&& to_canvas) {
  ClassMasks out(f.per_class.size());
  for (size_t c = 0; c < f.per_class.size(); ++c) {
    for (const Polyline& line : f.per_class[c]) {
      Polyline px;
      px.reserve(line.size());
      for (const Point2& u : line) px.push_back(to_canvas(u));
      out[c].push_back(polygon[c] ? draw_polygon_mask(px, g) : draw_line_mask(px, g));
    }
  }
  return out;
}

}  // namespace

NormalizedFrame normalize_frame(const std::vector<std::vector<Polyline>>& per_class,
                                const RasterGrid& g, double eps) {
  NormalizedFrame f;
  f.per_class.resize(per_class.size());
  const double sx = g.size_x + eps, sy = g.size_y + eps;
  for (size_t c = 0; c < per_class.size(); ++c) {
    for (const Polyline& line : per_class[c]) {
      Polyline n;
      n.reserve(line.size());
      for (const Point2& p : line) n.push_back({(p.x - g.origin_x) / sx, (p.y - g.origin_y) / sy});
      f.per_class[c].push_back(std::move(n));
    }
  }
  return f;
}

ClassMasks current_masks(const NormalizedFrame& f, const RasterGrid& g,
                         const std::vector<bool>& polygon) {
  return draw_frame(f, g, polygon, [&](const Point2& u) {
    // float64 throughout: metres, then canvas pixels.
    const double x = u.x * g.size_x + g.origin_x, y = u.y * g.size_y + g.origin_y;
    return Point2{(x - g.origin_x) / g.size_x * g.width, (y - g.origin_y) / g.size_y * g.height};
  });
}

ClassMasks warped_masks(const NormalizedFrame& prev, const Mat4& m, const RasterGrid& g,
                        const std::vector<bool>& polygon) {
  const float ox = static_cast<float>(g.origin_x), oy = static_cast<float>(g.origin_y);
  const float sx = static_cast<float>(g.size_x), sy = static_cast<float>(g.size_y);
  const float w = static_cast<float>(g.width), h = static_cast<float>(g.height);
  return draw_frame(prev, g, polygon, [&](const Point2& u) {
    const double x = u.x * g.size_x + g.origin_x, y = u.y * g.size_y + g.origin_y;
    // [x, y, 0, 1] through the 4 x 4 transform, float64, then float32.
    const float tx = static_cast<float>(m[0] * x + m[1] * y + m[2] * 0.0 + m[3]);
    const float ty = static_cast<float>(m[4] * x + m[5] * y + m[6] * 0.0 + m[7]);
    const float nx = std::min(1.0f, std::max(0.0f, (tx - ox) / sx));
    const float ny = std::min(1.0f, std::max(0.0f, (ty - oy) / sy));
    const float mx = nx * sx + ox, my = ny * sy + oy;
    return Point2{static_cast<double>((mx - ox) / sx * w), static_cast<double>((my - oy) / sy * h)};
  });
}

std::vector<ClassMatch> match_masks(const ClassMasks& src, const ClassMasks& tgt,
                                    double iou_thresh) {
  std::vector<ClassMatch> out(src.size());
  for (size_t c = 0; c < src.size(); ++c) {
    const auto& s = src[c];
    const auto& t = tgt[c];
    ClassMatch& m = out[c];
    m.src_to_tgt.assign(s.size(), -1);
    m.tgt_to_src.assign(t.size(), -1);
    if (s.empty() || t.empty()) continue;
    std::vector<double> cost(s.size() * t.size());
    bool any = false;
    for (size_t i = 0; i < s.size(); ++i) {
      for (size_t j = 0; j < t.size(); ++j) {
        const double iou = mask_iou(s[i], t[j]);
        cost[i * t.size() + j] = -iou;
        any = any || iou > iou_thresh;
      }
    }
    if (!any) continue;  // no pair could be kept
    const assignment::Assignment a =
        assignment::solve(cost, static_cast<int64_t>(s.size()), static_cast<int64_t>(t.size()));
    for (size_t i = 0; i < s.size(); ++i) {
      const int64_t j = a.row_to_col[i];
      if (j >= 0 && -cost[i * t.size() + static_cast<size_t>(j)] > iou_thresh) {
        m.src_to_tgt[i] = static_cast<int>(j);
        m.tgt_to_src[static_cast<size_t>(j)] = static_cast<int>(i);
      }
    }
  }
  return out;
}

}  // namespace dtcl::eval
