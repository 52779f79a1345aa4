#include "vis/camera_overlay.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "vis/colors.h"

namespace dtcl::vis {
namespace {

// Points closer than this in front of the camera are not drawn (metres).
constexpr double kMinDepth = 0.5;
// Densification step along each polyline before projection (metres).
constexpr double kStep = 0.25;

}  // namespace

cv::Mat draw_on_camera(const data::CameraInfo& camera, const std::vector<ScoredInstance>& vectors,
                       double ground_z, double score_thr) {
  cv::Mat img;
  if (!camera.image_path.empty()) img = cv::imread(camera.image_path, cv::IMREAD_COLOR);
  if (img.empty()) {
    img = cv::Mat(std::max(1, camera.height), std::max(1, camera.width), CV_8UC3,
                  cv::Scalar(90, 90, 90));
  }
  const Eigen::Matrix4d& P = camera.model2img;
  for (const ScoredInstance& v : vectors) {
    if (v.score < score_thr || v.points.size() < 2) continue;
    const auto c = class_color(v.label);
    const cv::Scalar color(c[0], c[1], c[2]);
    bool have_prev = false;
    cv::Point2d prev;
    for (size_t i = 1; i < v.points.size(); ++i) {
      const Point2 a = v.points[i - 1], b = v.points[i];
      const double len = std::hypot(b.x - a.x, b.y - a.y);
      const int steps = std::max(1, static_cast<int>(std::ceil(len / kStep)));
      for (int s = (i == 1 ? 0 : 1); s <= steps; ++s) {
        const double t = static_cast<double>(s) / steps;
        const Eigen::Vector4d q =
            P * Eigen::Vector4d(a.x + (b.x - a.x) * t, a.y + (b.y - a.y) * t, ground_z, 1.0);
        if (q.z() < kMinDepth) {
          have_prev = false;
          continue;
        }
        const cv::Point2d uv(q.x() / q.z(), q.y() / q.z());
        if (have_prev) {
          cv::line(img,
                   cv::Point(static_cast<int>(std::lround(prev.x * 16)),
                             static_cast<int>(std::lround(prev.y * 16))),
                   cv::Point(static_cast<int>(std::lround(uv.x * 16)),
                             static_cast<int>(std::lround(uv.y * 16))),
                   color, 3, cv::LINE_AA, 4);
        }
        prev = uv;
        have_prev = true;
      }
    }
  }
  return img;
}

double ground_height(const data::FrameInfo& frame) {
  // z_ego(p) = (R p + t).z = 0 at p = (0, 0, z): z = -t.z / R(2, 2).
  const Eigen::Matrix3d R = frame.model2ego.rotation.toRotationMatrix();
  if (std::abs(R(2, 2)) < 1e-6) return 0.0;
  return -frame.model2ego.translation.z() / R(2, 2);
}

cv::Mat draw_on_cameras(const data::FrameInfo& frame, const std::vector<ScoredInstance>& vectors,
                        double ground_z, double score_thr, int tile_width) {
  std::vector<cv::Mat> tiles;
  for (const data::CameraInfo& cam : frame.cameras) {
    cv::Mat img = draw_on_camera(cam, vectors, ground_z, score_thr);
    if (tile_width > 0 && img.cols != tile_width) {
      cv::resize(img, img, cv::Size(tile_width, std::max(1, img.rows * tile_width / img.cols)), 0,
                 0, cv::INTER_AREA);
    }
    cv::putText(img, cam.name, {8, 24}, cv::FONT_HERSHEY_SIMPLEX, 0.7, cv::Scalar(255, 255, 255), 2,
                cv::LINE_AA);
    tiles.push_back(img);
  }
  if (tiles.empty()) return cv::Mat(1, 1, CV_8UC3, cv::Scalar(0, 0, 0));
  int tw = 0, th = 0;
  for (const cv::Mat& t : tiles) {
    tw = std::max(tw, t.cols);
    th = std::max(th, t.rows);
  }
  const int cols = std::min<int>(3, static_cast<int>(tiles.size()));
  const int rows = (static_cast<int>(tiles.size()) + cols - 1) / cols;
  cv::Mat out(rows * th, cols * tw, CV_8UC3, cv::Scalar(0, 0, 0));
  for (size_t i = 0; i < tiles.size(); ++i) {
    const int r = static_cast<int>(i) / cols, c = static_cast<int>(i) % cols;
    tiles[i].copyTo(out(cv::Rect(c * tw, r * th, tiles[i].cols, tiles[i].rows)));
  }
  return out;
}

}  // namespace dtcl::vis
