// The PNG curves of `dtcl plot` from a metrics.jsonl.
#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>

#include "core/error.h"
#include "core/io/atomic_file.h"
#include "core/metrics_writer.h"
#include "test_paths.h"
#include "writers/curve_plot.h"

namespace dtcl::writers {
namespace {

TEST(CurvePlot, MetricsToPngs) {
  const std::string dir = test::make_temp_dir("plot");
  {
    MetricsWriter mw(dir + "/metrics.jsonl", false);
    for (int i = 1; i <= 5; ++i) {
      mw.write(
          {{"kind", "train"}, {"iter", i * 10}, {"epoch", 0}, {"loss", 5.0 / i}, {"lr", 1e-3}});
    }
    mw.write({{"kind", "eval"}, {"iter", 50}, {"mAP", 0.3}});
  }
  const auto curves = curves_from_metrics(dir + "/metrics.jsonl");
  ASSERT_EQ(curves.size(), 3u);
  EXPECT_EQ(curves[0].name, "train_loss");
  ASSERT_EQ(curves[0].points.size(), 5u);
  EXPECT_DOUBLE_EQ(curves[0].points[4].first, 50.0);
  EXPECT_DOUBLE_EQ(curves[0].points[4].second, 1.0);
  EXPECT_EQ(curves[2].name, "val_mAP");
  const auto files = plot_metrics(dir + "/metrics.jsonl", dir + "/plots");
  ASSERT_EQ(files.size(), 3u);
  const cv::Mat img = cv::imread(files[0]);
  ASSERT_FALSE(img.empty());
  EXPECT_EQ(img.cols, 640);
  EXPECT_EQ(img.rows, 400);
  // The first point (iter 10, loss 5 = the maximum) sits at the top-left
  // corner of the plot area, drawn in the line colour.
  const cv::Vec3b px = img.at<cv::Vec3b>(40, 70);
  EXPECT_NEAR(px[0], 180, 40);
  EXPECT_NEAR(px[1], 90, 40);
  EXPECT_NEAR(px[2], 20, 40);
}

TEST(CurvePlot, EmptyMetricsIsADataError) {
  const std::string dir = test::make_temp_dir("plot_empty");
  io::write_file_atomic(dir + "/metrics.jsonl", "");
  DTCL_EXPECT_THROW_WITH(plot_metrics(dir + "/metrics.jsonl", dir + "/p"),
                         dir + "/metrics.jsonl: no train or eval records to plot");
}

}  // namespace
}  // namespace dtcl::writers
