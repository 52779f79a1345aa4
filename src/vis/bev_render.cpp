#include "vis/bev_render.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "core/error.h"
#include "vis/colors.h"

namespace dtcl::vis {
namespace {

cv::Scalar color_of(int label) {
  const auto c = class_color(label);
  return cv::Scalar(c[0], c[1], c[2]);
}

// OpenCV draws with integer pixels in fixed point; 4 fractional bits keep
// sub-pixel placement.
constexpr int kShift = 4;
cv::Point fixed(const cv::Point2d& p) {
  return {static_cast<int>(std::lround(p.x * (1 << kShift))),
          static_cast<int>(std::lround(p.y * (1 << kShift)))};
}

template <typename ToPixel>
void draw_line(cv::Mat& img, const Polyline& line, const ToPixel& to_px, const cv::Scalar& color,
               int thickness) {
  std::vector<cv::Point> pts;
  pts.reserve(line.size());
  for (const Point2& p : line) pts.push_back(fixed(to_px(p)));
  if (pts.size() == 1) pts.push_back(pts[0]);
  cv::polylines(img, pts, false, color, thickness, cv::LINE_AA, kShift);
}

}  // namespace

BevView BevView::from_range(const std::vector<double>& pc_range, double px_per_m) {
  DTCL_CHECK(pc_range.size() == 4 && pc_range[0] < pc_range[2] && pc_range[1] < pc_range[3],
             ErrorKind::kConfig, "data.pc_range",
             "expected [xmin, ymin, xmax, ymax] with min < max");
  BevView v;
  v.x_min = pc_range[0];
  v.y_min = pc_range[1];
  v.x_max = pc_range[2];
  v.y_max = pc_range[3];
  v.px_per_m = px_per_m;
  return v;
}

int BevView::width() const { return static_cast<int>(std::lround((x_max - x_min) * px_per_m)); }
int BevView::height() const { return static_cast<int>(std::lround((y_max - y_min) * px_per_m)); }

cv::Point2d BevView::to_pixel(const Point2& p) const {
  return {(p.x - x_min) * px_per_m, (y_max - p.y) * px_per_m};
}

cv::Mat draw_bev(const std::vector<ScoredInstance>& vectors, const BevView& view, double score_thr,
                 const std::string& title) {
  cv::Mat img(view.height(), view.width(), CV_8UC3, cv::Scalar(255, 255, 255));
  // The ego car: a small grey box at the origin, pointing forward.
  const cv::Point2d o = view.to_pixel({0.0, 0.0});
  const double hw = 0.9 * view.px_per_m, hl = 2.2 * view.px_per_m;
  cv::rectangle(img, fixed({o.x - hw, o.y - hl}), fixed({o.x + hw, o.y + hl}),
                cv::Scalar(120, 120, 120), cv::FILLED, cv::LINE_AA, kShift);
  auto to_px = [&](const Point2& p) { return view.to_pixel(p); };
  for (const ScoredInstance& v : vectors) {
    if (v.score < score_thr) continue;
    draw_line(img, v.points, to_px, color_of(v.label), view.line_px);
    if (!v.points.empty()) {
      cv::circle(img, fixed(to_px(v.points.front())), view.line_px + 1, color_of(v.label),
                 cv::FILLED, cv::LINE_AA, kShift);
    }
  }
  cv::putText(img, title, {6, 18}, cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(0, 0, 0), 1,
              cv::LINE_AA);
  cv::rectangle(img, {0, 0}, {img.cols - 1, img.rows - 1}, cv::Scalar(0, 0, 0), 1);
  return img;
}

cv::Mat draw_pred_beside_gt(const std::vector<ScoredInstance>& preds,
                            const std::vector<MapInstance>& gts, const BevView& view,
                            double score_thr) {
  std::vector<ScoredInstance> gt_scored;
  gt_scored.reserve(gts.size());
  for (const MapInstance& g : gts) gt_scored.push_back({g.label, 1.0, g.points});
  char title[64];
  std::snprintf(title, sizeof(title), "pred (score >= %.2f)", score_thr);
  cv::Mat left = draw_bev(preds, view, score_thr, title);
  cv::Mat right = draw_bev(gt_scored, view, -HUGE_VAL, "GT");
  cv::Mat out;
  cv::hconcat(left, right, out);
  return out;
}

std::vector<cv::Mat> rasterize(const std::vector<ScoredInstance>& vectors, int num_classes,
                               const BevView& view, double score_thr) {
  std::vector<cv::Mat> masks;
  for (int c = 0; c < num_classes; ++c)
    masks.emplace_back(view.height(), view.width(), CV_8U, cv::Scalar(0));
  auto to_px = [&](const Point2& p) { return view.to_pixel(p); };
  for (const ScoredInstance& v : vectors) {
    if (v.score < score_thr || v.label < 0 || v.label >= num_classes) continue;
    draw_line(masks[static_cast<size_t>(v.label)], v.points, to_px, cv::Scalar(255), view.line_px);
  }
  // Binary occupancy: anti-aliased edges are thresholded away.
  for (cv::Mat& m : masks) cv::threshold(m, m, 127, 255, cv::THRESH_BINARY);
  return masks;
}

cv::Mat raster_picture(const std::vector<cv::Mat>& masks) {
  if (masks.empty()) return cv::Mat(1, 1, CV_8UC3, cv::Scalar(0, 0, 0));
  cv::Mat img(masks[0].size(), CV_8UC3, cv::Scalar(0, 0, 0));
  for (size_t c = 0; c < masks.size(); ++c) img.setTo(color_of(static_cast<int>(c)), masks[c]);
  return img;
}

cv::Mat merge_scene(const std::vector<SceneFrame>& frames, double px_per_m, double score_thr) {
  std::vector<std::pair<int, Polyline>> lines;  // label, global polyline
  Polyline trajectory;
  double x0 = HUGE_VAL, y0 = HUGE_VAL, x1 = -HUGE_VAL, y1 = -HUGE_VAL;
  auto grow = [&](const Point2& p) {
    x0 = std::min(x0, p.x);
    y0 = std::min(y0, p.y);
    x1 = std::max(x1, p.x);
    y1 = std::max(y1, p.y);
  };
  for (const SceneFrame& f : frames) {
    const Eigen::Vector3d e = f.model2global * Eigen::Vector3d(0, 0, 0);
    trajectory.push_back({e.x(), e.y()});
    grow(trajectory.back());
    for (const ScoredInstance& v : f.vectors) {
      if (v.score < score_thr) continue;
      Polyline g;
      for (const Point2& p : v.points) {
        const Eigen::Vector3d q = f.model2global * Eigen::Vector3d(p.x, p.y, 0.0);
        g.push_back({q.x(), q.y()});
        grow(g.back());
      }
      lines.emplace_back(v.label, std::move(g));
    }
  }
  if (frames.empty()) return cv::Mat(1, 1, CV_8UC3, cv::Scalar(0, 0, 0));
  const double margin = 5.0;
  x0 -= margin;
  y0 -= margin;
  x1 += margin;
  y1 += margin;
  const int w = std::max(1, static_cast<int>(std::lround((x1 - x0) * px_per_m)));
  const int h = std::max(1, static_cast<int>(std::lround((y1 - y0) * px_per_m)));
  auto to_px = [&](const Point2& p) {
    return cv::Point2d((p.x - x0) * px_per_m, (y1 - p.y) * px_per_m);
  };
  // Each frame's lines are drawn faintly on their own layer and added: what
  // many frames agree on comes out strong, one-frame noise stays faint.
  cv::Mat acc(h, w, CV_32FC3, cv::Scalar(0, 0, 0));
  const float alpha = static_cast<float>(std::min(1.0, 3.0 / std::max<size_t>(1, frames.size())));
  for (const auto& [label, g] : lines) {
    cv::Mat layer(h, w, CV_8UC3, cv::Scalar(0, 0, 0));
    draw_line(layer, g, to_px, color_of(label), 2);
    cv::Mat lf;
    layer.convertTo(lf, CV_32FC3, alpha / 255.0);
    acc += lf;
  }
  cv::Mat img(h, w, CV_8UC3, cv::Scalar(255, 255, 255));
  for (int r = 0; r < h; ++r) {
    for (int c = 0; c < w; ++c) {
      const cv::Vec3f a = acc.at<cv::Vec3f>(r, c);
      const float s = std::max({a[0], a[1], a[2]});
      if (s <= 0.f) continue;
      const float k = std::min(1.f, s);
      cv::Vec3b& px = img.at<cv::Vec3b>(r, c);
      for (int ch = 0; ch < 3; ++ch) {
        const float col = a[ch] / s * 255.f;
        px[ch] = cv::saturate_cast<uchar>(255.f * (1.f - k) + col * k);
      }
    }
  }
  draw_line(img, trajectory, to_px, cv::Scalar(90, 90, 90), 1);
  return img;
}

void write_video(const std::vector<cv::Mat>& frames, const std::string& path, double fps) {
  DTCL_CHECK(!frames.empty(), ErrorKind::kIo, path, "no frames to write");
  const bool mp4 = path.size() >= 4 && path.substr(path.size() - 4) == ".mp4";
  const int fourcc = mp4 ? cv::VideoWriter::fourcc('m', 'p', '4', 'v')
                         : cv::VideoWriter::fourcc('M', 'J', 'P', 'G');
  cv::VideoWriter writer(path, fourcc, fps, frames[0].size(), true);
  DTCL_CHECK(writer.isOpened(), ErrorKind::kIo, path, "cannot open a video writer");
  for (const cv::Mat& f : frames) {
    DTCL_CHECK(f.size() == frames[0].size() && f.type() == CV_8UC3, ErrorKind::kIo, path,
               "video frames must all be BGR images of one size");
    writer.write(f);
  }
}

}  // namespace dtcl::vis
