// PNG training curves from a work directory's metrics.jsonl (`dtcl plot`):
// one picture per logged quantity (loss and each loss term, lr, gradient
// norm, data-wait share, validation mAP), drawn with OpenCV.
//
//   auto files = plot_metrics(work_dir + "/metrics.jsonl", work_dir + "/plots");
#pragma once

#include <string>
#include <utility>
#include <vector>

namespace dtcl::writers {

/// One series: (x, y) points in drawing order.
struct Curve {
  std::string name;
  std::vector<std::pair<double, double>> points;
};

/// Draws `curve` (x = iteration) as a `width` × `height` PNG at `path`, with
/// axes, five ticks per axis and the name as title. Throws dtcl::Error(kIo)
/// if the file cannot be written, kData if the curve has no finite point.
void draw_curve_png(const Curve& curve, const std::string& path, int width = 640, int height = 400);

/// Extracts every numeric field of the "train" records (x = "iter") and the
/// "mAP" of the "eval" records from `metrics_path`.
std::vector<Curve> curves_from_metrics(const std::string& metrics_path);

/// Writes `<out_dir>/<kind>_<name>.png` for each curve; returns the paths.
std::vector<std::string> plot_metrics(const std::string& metrics_path, const std::string& out_dir);

}  // namespace dtcl::writers
