#include "writers/curve_plot.h"

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <map>

#include "core/error.h"
#include "core/io/atomic_file.h"
#include "core/metrics_writer.h"
#include "core/str_format.h"

namespace dtcl::writers {
namespace {

std::string tick_label(double v) { return str_format("%.3g", v); }

}  // namespace

void draw_curve_png(const Curve& curve, const std::string& path, int width, int height) {
  double x0 = INFINITY, x1 = -INFINITY, y0 = INFINITY, y1 = -INFINITY;
  for (const auto& [x, y] : curve.points) {
    if (!std::isfinite(x) || !std::isfinite(y)) continue;
    x0 = std::min(x0, x);
    x1 = std::max(x1, x);
    y0 = std::min(y0, y);
    y1 = std::max(y1, y);
  }
  DTCL_CHECK(x0 <= x1, ErrorKind::kData, curve.name, "no finite point to plot");
  if (x1 - x0 < 1e-12) {
    x0 -= 0.5;
    x1 += 0.5;
  }
  if (y1 - y0 < 1e-12) {
    y0 -= 0.5;
    y1 += 0.5;
  }
  const int left = 70, right = 20, top = 40, bottom = 45;
  cv::Mat img(height, width, CV_8UC3, cv::Scalar(255, 255, 255));
  const int pw = width - left - right, ph = height - top - bottom;
  auto px = [&](double x) {
    return left + static_cast<int>(std::lround((x - x0) / (x1 - x0) * pw));
  };
  auto py = [&](double y) {
    return top + ph - static_cast<int>(std::lround((y - y0) / (y1 - y0) * ph));
  };
  const cv::Scalar axis(60, 60, 60), grid(225, 225, 225), line(180, 90, 20);
  for (int k = 0; k <= 4; ++k) {
    const double fx = x0 + (x1 - x0) * k / 4.0, fy = y0 + (y1 - y0) * k / 4.0;
    cv::line(img, {px(fx), top}, {px(fx), top + ph}, grid, 1);
    cv::line(img, {left, py(fy)}, {left + pw, py(fy)}, grid, 1);
    cv::putText(img, tick_label(fx), {px(fx) - 15, top + ph + 18}, cv::FONT_HERSHEY_SIMPLEX, 0.4,
                axis, 1, cv::LINE_AA);
    cv::putText(img, tick_label(fy), {5, py(fy) + 4}, cv::FONT_HERSHEY_SIMPLEX, 0.4, axis, 1,
                cv::LINE_AA);
  }
  cv::rectangle(img, {left, top}, {left + pw, top + ph}, axis, 1);
  cv::putText(img, curve.name, {left, 25}, cv::FONT_HERSHEY_SIMPLEX, 0.6, axis, 1, cv::LINE_AA);
  cv::putText(img, "iteration", {left + pw / 2 - 30, height - 8}, cv::FONT_HERSHEY_SIMPLEX, 0.45,
              axis, 1, cv::LINE_AA);
  bool have_prev = false;
  cv::Point prev;
  for (const auto& [x, y] : curve.points) {
    if (!std::isfinite(x) || !std::isfinite(y)) {
      have_prev = false;
      continue;
    }
    const cv::Point p(px(x), py(y));
    if (have_prev)
      cv::line(img, prev, p, line, 2, cv::LINE_AA);
    else
      cv::circle(img, p, 2, line, cv::FILLED);
    prev = p;
    have_prev = true;
  }
  std::vector<uchar> png;
  DTCL_CHECK(cv::imencode(".png", img, png), ErrorKind::kIo, path, "PNG encoding failed");
  io::write_file_atomic(path, std::string(png.begin(), png.end()));
}

std::vector<Curve> curves_from_metrics(const std::string& metrics_path) {
  const auto recs = read_metrics(metrics_path);
  std::map<std::string, Curve> by_name;
  std::vector<std::string> order;
  auto add = [&](const std::string& name, double x, double y) {
    auto it = by_name.find(name);
    if (it == by_name.end()) {
      it = by_name.emplace(name, Curve{name, {}}).first;
      order.push_back(name);
    }
    it->second.points.emplace_back(x, y);
  };
  for (const auto& r : recs) {
    if (!r.is_object() || !r.contains("iter") || !r["iter"].is_number()) continue;
    const double x = r["iter"].get<double>();
    const std::string kind = r.value("kind", std::string());
    if (kind == "train") {
      for (const auto& [k, v] : r.items()) {
        if (k == "iter" || k == "epoch" || !v.is_number()) continue;
        add("train_" + k, x, v.get<double>());
      }
    } else if (kind == "eval" && r.contains("mAP") && r["mAP"].is_number()) {
      add("val_mAP", x, r["mAP"].get<double>());
    }
  }
  std::vector<Curve> out;
  for (const auto& n : order) out.push_back(by_name[n]);
  return out;
}

std::vector<std::string> plot_metrics(const std::string& metrics_path, const std::string& out_dir) {
  const auto curves = curves_from_metrics(metrics_path);
  DTCL_CHECK(!curves.empty(), ErrorKind::kData, metrics_path, "no train or eval records to plot");
  io::make_dirs(out_dir);
  std::vector<std::string> files;
  for (const auto& c : curves) {
    const std::string path = out_dir + "/" + c.name + ".png";
    draw_curve_png(c, path);
    files.push_back(path);
  }
  return files;
}

}  // namespace dtcl::writers
