#include "synth/preview.h"

#include <opencv2/imgproc.hpp>

#include "core/error.h"

namespace dtcl::synth {

cv::Mat bev_panel(const World& world, const Pose3& lidar2global, int height) {
  const int width = height / 2;
  const double ppm = height / 60.0;  // pixels per metre
  cv::Mat img(height, width, CV_8UC3, cv::Scalar(250, 250, 250));
  const Pose3 global2lidar = lidar2global.inverse();
  auto px = [&](const Vec2& g) {
    const Eigen::Vector3d l = global2lidar * Eigen::Vector3d(g.x(), g.y(), 0.0);
    return cv::Point2d((l.x() + 15.0) * ppm, (30.0 - l.y()) * ppm);
  };
  auto draw = [&](const std::vector<Vec2>& line, bool closed, const cv::Scalar& colour) {
    std::vector<cv::Point> pts;
    for (const auto& p : line) {
      const cv::Point2d q = px(p);
      pts.emplace_back(cvRound(q.x * 16), cvRound(q.y * 16));
    }
    if (pts.size() < 2) return;
    cv::polylines(img, pts, closed, colour, 2, cv::LINE_AA, 4);
  };
  for (const auto& c : world.curbs) draw(c, false, cv::Scalar(60, 160, 40));
  for (const auto& d : world.dividers) draw(d.line, false, cv::Scalar(20, 130, 240));
  for (const auto& c : world.crossings) draw(c.ring, true, cv::Scalar(200, 90, 30));
  // The ego car at the lidar origin (lidar is ~0.94 m ahead of the ego origin).
  const cv::Point2d o((15.0) * ppm, 30.0 * ppm);
  cv::rectangle(img, cv::Point2d(o.x - 0.95 * ppm, o.y - 1.5 * ppm),
                cv::Point2d(o.x + 0.95 * ppm, o.y + 3.3 * ppm), cv::Scalar(40, 40, 40), cv::FILLED);
  cv::rectangle(img, cv::Point(0, 0), cv::Point(width - 1, height - 1), cv::Scalar(0, 0, 0), 1);
  return img;
}

cv::Mat contact_sheet(const World& world, const std::vector<cv::Mat>& images,
                      const Pose3& lidar2global) {
  DTCL_CHECK(images.size() == 6, ErrorKind::kRuntime, "synth preview", "expected 6 images, got ",
             images.size());
  const int w = images[0].cols, h = images[0].rows;
  const int order[2][3] = {{2, 0, 1}, {4, 3, 5}};
  const int bev_h = 2 * h, bev_w = bev_h / 2;
  cv::Mat sheet(2 * h, 3 * w + bev_w, CV_8UC3, cv::Scalar(255, 255, 255));
  for (int r = 0; r < 2; ++r) {
    for (int c = 0; c < 3; ++c) {
      images[order[r][c]].copyTo(sheet(cv::Rect(c * w, r * h, w, h)));
    }
  }
  bev_panel(world, lidar2global, bev_h).copyTo(sheet(cv::Rect(3 * w, 0, bev_w, bev_h)));
  return sheet;
}

}  // namespace dtcl::synth
