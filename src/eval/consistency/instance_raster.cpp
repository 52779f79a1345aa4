#include "eval/consistency/instance_raster.h"

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <limits>

namespace dtcl::eval {
namespace {

// Pixels around the instance's vertices that drawing (half the thickness
// plus the round caps) and the small-mask dilation (kernel radius 3) can
// reach; the crop is this much larger than the vertices' box, so cropping
// never changes a pixel.
int crop_margin(const RasterGrid& g) { return g.thickness + kSmallMaskKernel / 2 + 2; }

// numpy's float → int32 cast (truncation toward zero), kept finite.
int to_int32(double v) {
  if (!(v == v)) return std::numeric_limits<int>::min();
  const double lim = 1e9;  // far outside any canvas; avoids overflow
  return static_cast<int>(std::max(-lim, std::min(lim, v)));
}

struct Crop {
  int x0 = 0, y0 = 0, x1 = 0, y1 = 0;  // inclusive-exclusive
  bool empty() const { return x1 <= x0 || y1 <= y0; }
};

Crop crop_of(const std::vector<cv::Point>& pts, const RasterGrid& g) {
  int minx = std::numeric_limits<int>::max(), miny = minx;
  int maxx = std::numeric_limits<int>::min(), maxy = maxx;
  for (const cv::Point& p : pts) {
    minx = std::min(minx, p.x);
    maxx = std::max(maxx, p.x);
    miny = std::min(miny, p.y);
    maxy = std::max(maxy, p.y);
  }
  const int m = crop_margin(g);
  Crop c;
  c.x0 = std::max(0, minx - m);
  c.y0 = std::max(0, miny - m);
  c.x1 = std::min(g.width, maxx + m + 1);
  c.y1 = std::min(g.height, maxy + m + 1);
  return c;
}

// A zeroed h x w canvas over a per-thread buffer (no allocation per mask).
cv::Mat scratch(int h, int w, int which) {
  thread_local std::vector<uint8_t> buf[2];
  std::vector<uint8_t>& b = buf[which];
  const size_t n = static_cast<size_t>(h) * static_cast<size_t>(w);
  if (b.size() < n) b.resize(n);
  std::fill(b.begin(), b.begin() + static_cast<ptrdiff_t>(n), uint8_t{0});
  return cv::Mat(h, w, CV_8U, b.data());
}

// Shrinks the mask to the box of its set pixels, counts them, and applies
// MapTracker's small-mask dilation.
InstanceMask finish(cv::Mat& canvas, const Crop& c) {
  int64_t area = cv::countNonZero(canvas);
  if (area < kSmallMaskPixels) {
    static const cv::Mat kernel =
        cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(kSmallMaskKernel, kSmallMaskKernel));
    cv::Mat dilated = scratch(canvas.rows, canvas.cols, 1);
    cv::dilate(canvas, dilated, kernel);
    canvas = dilated;
    area = cv::countNonZero(canvas);
  }
  InstanceMask m;
  m.area = area;
  if (area == 0) return m;
  const cv::Rect box = cv::boundingRect(canvas);
  m.x0 = c.x0 + box.x;
  m.y0 = c.y0 + box.y;
  m.w = box.width;
  m.h = box.height;
  m.px.resize(static_cast<size_t>(m.w) * static_cast<size_t>(m.h));
  for (int y = 0; y < m.h; ++y) {
    const uint8_t* row = canvas.ptr<uint8_t>(box.y + y) + box.x;
    std::copy(row, row + m.w, m.px.begin() + static_cast<ptrdiff_t>(y) * m.w);
  }
  return m;
}

// PIL's scanline fill (Pillow 9.x ImagingDrawPolygon / polygon_generic, as
// reconstructed and checked against Pillow 9.4: tests/eval/
// cmap_raster_parity_test.cpp): edges between consecutive int vertices (and
// a closing edge when the ends differ); horizontal edges drawn whole; on
// each row y the crossings x = (y - y_lo) * dx + x_lo in float32 of the
// edges spanning y (an edge's upper end counted twice, except on the last
// row), sorted, filled pairwise from round-half-up to round-half-down.
// Writes into `canvas`, the crop `c` of the full canvas.
void fill_polygon_like_pil(const std::vector<cv::Point>& v, const RasterGrid& g, const Crop& c,
                           cv::Mat& canvas) {
  auto hline = [&](int x0, int y, int x1) {
    if (y < 0 || y >= g.height) return;
    if (x0 > x1) std::swap(x0, x1);
    x0 = std::max(x0, 0);
    x1 = std::min(x1, g.width - 1);
    if (x0 > x1 || y < c.y0 || y >= c.y1) return;
    uint8_t* row = canvas.ptr<uint8_t>(y - c.y0);
    for (int x = std::max(x0, c.x0); x <= std::min(x1, c.x1 - 1); ++x) row[x - c.x0] = 1;
  };
  auto round_up = [](float f) {
    return static_cast<int>(f >= 0.0f ? std::floor(f + 0.5f) : -std::floor(std::fabs(f) + 0.5f));
  };
  auto round_down = [](float f) {
    return static_cast<int>(f >= 0.0f ? std::ceil(f - 0.5f) : -std::ceil(std::fabs(f) - 0.5f));
  };
  struct Edge {
    int x_lo, y_lo, y_hi;
    float dx;
  };
  std::vector<Edge> edges;
  int ymin = g.height - 1, ymax = 0;
  auto add = [&](cv::Point a, cv::Point b) {
    ymin = std::min(ymin, std::min(a.y, b.y));
    ymax = std::max(ymax, std::max(a.y, b.y));
    if (a.y == b.y) {
      hline(std::min(a.x, b.x), a.y, std::max(a.x, b.x));
      return;
    }
    if (a.y > b.y) std::swap(a, b);
    edges.push_back({a.x, a.y, b.y, static_cast<float>(b.x - a.x) / static_cast<float>(b.y - a.y)});
  };
  for (size_t i = 0; i + 1 < v.size(); ++i) add(v[i], v[i + 1]);
  if (v.size() > 1 && v.back() != v.front()) add(v.back(), v.front());
  ymin = std::max(ymin, 0);
  ymax = std::min(ymax, g.height);
  std::vector<float> xx;
  for (int y = ymin; y <= ymax; ++y) {
    xx.clear();
    for (const Edge& e : edges) {
      if (y < e.y_lo || y > e.y_hi) continue;
      const float x = static_cast<float>(y - e.y_lo) * e.dx + static_cast<float>(e.x_lo);
      xx.push_back(x);
      if (y == e.y_hi && y < ymax) xx.push_back(x);
    }
    std::sort(xx.begin(), xx.end());
    for (size_t i = 1; i < xx.size(); i += 2) hline(round_up(xx[i - 1]), y, round_down(xx[i]));
  }
}

}  // namespace

InstanceMask draw_line_mask(const Polyline& pts, const RasterGrid& g) {
  std::vector<cv::Point> ip;
  ip.reserve(pts.size());
  for (const Point2& p : pts) ip.emplace_back(to_int32(p.x), to_int32(p.y));
  if (ip.empty()) return {};
  const Crop c = crop_of(ip, g);
  if (c.empty()) return {};
  for (cv::Point& p : ip) p -= cv::Point(c.x0, c.y0);  // integer shift: same pixels
  cv::Mat canvas = scratch(c.y1 - c.y0, c.x1 - c.x0, 0);
  const std::vector<std::vector<cv::Point>> lines{ip};
  cv::polylines(canvas, lines, /*isClosed=*/false, cv::Scalar(1), g.thickness, cv::LINE_8);
  return finish(canvas, c);
}

InstanceMask draw_polygon_mask(const Polyline& pts, const RasterGrid& g) {
  if (pts.empty()) return {};
  // PIL (9.x) truncates the float vertices to int; MapTracker closes the
  // ring (on the float vertices) when its ends differ.
  std::vector<cv::Point> v;
  v.reserve(pts.size() + 1);
  for (const Point2& p : pts) v.emplace_back(to_int32(p.x), to_int32(p.y));
  if (pts.front() != pts.back()) v.push_back(v.front());
  const Crop c = crop_of(v, g);
  if (c.empty()) return {};
  cv::Mat canvas = scratch(c.y1 - c.y0, c.x1 - c.x0, 0);
  fill_polygon_like_pil(v, g, c, canvas);
  return finish(canvas, c);
}

double mask_iou(const InstanceMask& a, const InstanceMask& b) {
  if (a.area == 0 || b.area == 0) return 0.0;
  const int x0 = std::max(a.x0, b.x0), x1 = std::min(a.x0 + a.w, b.x0 + b.w);
  const int y0 = std::max(a.y0, b.y0), y1 = std::min(a.y0 + a.h, b.y0 + b.h);
  int64_t inter = 0;
  for (int y = y0; y < y1; ++y) {
    const uint8_t* ra = a.px.data() + static_cast<ptrdiff_t>(y - a.y0) * a.w - a.x0;
    const uint8_t* rb = b.px.data() + static_cast<ptrdiff_t>(y - b.y0) * b.w - b.x0;
    for (int x = x0; x < x1; ++x) inter += ra[x] & rb[x];
  }
  if (inter == 0) return 0.0;
  const int64_t uni = a.area + b.area - inter;
  return static_cast<double>(inter) / static_cast<double>(uni);
}

}  // namespace dtcl::eval
