#include "data/pipeline/image_pipeline.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/error.h"
#include "core/random.h"

namespace dtcl::data::pipeline {

ImageGeometry image_geometry(int width, int height, const ImageOptions& opt) {
  ImageGeometry g;
  g.width = width;
  g.height = height;
  // MapTR: int(img.shape * scale) — truncation.
  g.resized_w = static_cast<int>(width * opt.scale);
  g.resized_h = static_cast<int>(height * opt.scale);
  const int d = std::max(1, opt.pad_divisor);
  g.padded_w = (g.resized_w + d - 1) / d * d;
  g.padded_h = (g.resized_h + d - 1) / d * d;
  g.img_aug = Eigen::Matrix4d::Identity();
  g.img_aug(0, 0) = opt.scale;
  g.img_aug(1, 1) = opt.scale;
  return g;
}

int jpeg_reduction(double scale) {
  for (int r : {8, 4, 2})
    if (1.0 / r >= scale - 1e-12) return r;
  return 1;
}

std::vector<uint8_t> decode_image(const std::string& path, int reduction, int& width, int& height) {
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  DTCL_CHECK(in.good(), ErrorKind::kData, path, "image file not found");
  const std::streamsize size = in.tellg();
  in.seekg(0);
  std::vector<uint8_t> bytes(static_cast<size_t>(std::max<std::streamsize>(size, 0)));
  in.read(reinterpret_cast<char*>(bytes.data()), size);
  const bool jpeg = bytes.size() >= 2 && bytes[0] == 0xFF && bytes[1] == 0xD8;
  if (jpeg) {
    // libjpeg decodes a truncated file with a warning only; refuse it. The
    // end-of-image marker may be followed by padding bytes.
    size_t end = bytes.size();
    while (end > 2 && bytes[end - 1] == 0x00) --end;
    DTCL_CHECK(end >= 4 && bytes[end - 2] == 0xFF && bytes[end - 1] == 0xD9, ErrorKind::kData, path,
               "truncated JPEG (no end-of-image marker)");
  }
  int flags = cv::IMREAD_COLOR;
  if (jpeg && reduction == 2) flags = cv::IMREAD_REDUCED_COLOR_2;
  if (jpeg && reduction == 4) flags = cv::IMREAD_REDUCED_COLOR_4;
  if (jpeg && reduction == 8) flags = cv::IMREAD_REDUCED_COLOR_8;
  cv::Mat img =
      cv::imdecode(cv::Mat(1, static_cast<int>(bytes.size()), CV_8UC1, bytes.data()), flags);
  DTCL_CHECK(!img.empty(), ErrorKind::kData, path, "cannot decode image (not a JPEG or PNG?)");
  if (!jpeg && reduction > 1) {
    cv::Mat small;
    cv::resize(
        img, small,
        cv::Size((img.cols + reduction - 1) / reduction, (img.rows + reduction - 1) / reduction), 0,
        0, cv::INTER_AREA);
    img = small;
  }
  width = img.cols;
  height = img.rows;
  if (!img.isContinuous()) img = img.clone();
  return std::vector<uint8_t>(img.data, img.data + img.total() * 3);
}

void photometric_distortion(float* bgr, int width, int height, std::mt19937_64& rng) {
  std::uniform_int_distribution<int> coin(0, 1);
  auto uniform = [&](double a, double b) {
    return std::uniform_real_distribution<double>(a, b)(rng);
  };
  const size_t n = static_cast<size_t>(width) * static_cast<size_t>(height) * 3;
  cv::Mat img(height, width, CV_32FC3, bgr);
  if (coin(rng)) {
    const float delta = static_cast<float>(uniform(-32.0, 32.0));
    for (size_t i = 0; i < n; ++i) bgr[i] += delta;
  }
  const int mode = coin(rng);  // 1: contrast first, 0: contrast last
  auto contrast = [&] {
    if (coin(rng)) {
      const float alpha = static_cast<float>(uniform(0.5, 1.5));
      for (size_t i = 0; i < n; ++i) bgr[i] *= alpha;
    }
  };
  if (mode == 1) contrast();
  cv::Mat hsv;
  cv::cvtColor(img, hsv, cv::COLOR_BGR2HSV);
  float* h = hsv.ptr<float>();
  if (coin(rng)) {
    const float s = static_cast<float>(uniform(0.5, 1.5));
    for (size_t i = 1; i < n; i += 3) h[i] *= s;
  }
  if (coin(rng)) {
    const float d = static_cast<float>(uniform(-18.0, 18.0));
    for (size_t i = 0; i < n; i += 3) {
      h[i] += d;
      if (h[i] > 360.f) h[i] -= 360.f;
      if (h[i] < 0.f) h[i] += 360.f;
    }
  }
  cv::cvtColor(hsv, img, cv::COLOR_HSV2BGR);
  if (mode == 0) contrast();
  if (coin(rng)) {
    std::array<int, 3> perm{0, 1, 2};
    dtcl::shuffle(perm.begin(), perm.end(), rng);
    for (size_t i = 0; i < n; i += 3) {
      const float c[3] = {bgr[i], bgr[i + 1], bgr[i + 2]};
      for (int k = 0; k < 3; ++k) bgr[i + static_cast<size_t>(k)] = c[perm[static_cast<size_t>(k)]];
    }
  }
}

void load_image(const std::string& path, const ImageOptions& opt, std::mt19937_64* rng, float* chw,
                const ImageGeometry& geom) {
  const int r = jpeg_reduction(opt.scale);
  int w = 0, h = 0;
  std::vector<uint8_t> px = decode_image(path, r, w, h);
  const int want_w = (geom.width + r - 1) / r, want_h = (geom.height + r - 1) / r;
  DTCL_CHECK(w == want_w && h == want_h, ErrorKind::kData, path, "image is ", w * r, "x", h * r,
             " (decoded at 1/", r, "), the table says ", geom.width, "x", geom.height);
  cv::Mat src(h, w, CV_8UC3, px.data());
  cv::Mat resized;
  if (w == geom.resized_w && h == geom.resized_h) {
    resized = src;
  } else {
    cv::resize(src, resized, cv::Size(geom.resized_w, geom.resized_h), 0, 0, cv::INTER_LINEAR);
  }
  cv::Mat f;
  resized.convertTo(f, CV_32FC3);
  if (opt.photometric && rng) photometric_distortion(f.ptr<float>(), f.cols, f.rows, *rng);
  const size_t plane = static_cast<size_t>(geom.padded_w) * static_cast<size_t>(geom.padded_h);
  std::fill(chw, chw + 3 * plane, 0.0f);
  float scale[3], shift[3];
  for (int c = 0; c < 3; ++c) {
    scale[c] = static_cast<float>(1.0 / opt.std[static_cast<size_t>(c)]);
    shift[c] = static_cast<float>(opt.mean[static_cast<size_t>(c)]);
  }
  for (int y = 0; y < geom.resized_h; ++y) {
    const float* row = f.ptr<float>(y);
    float* out_r = chw + static_cast<size_t>(y) * geom.padded_w;
    float* out_g = out_r + plane;
    float* out_b = out_g + plane;
    for (int x = 0; x < geom.resized_w; ++x) {
      // BGR in, RGB planes out.
      out_r[x] = (row[3 * x + 2] - shift[0]) * scale[0];
      out_g[x] = (row[3 * x + 1] - shift[1]) * scale[1];
      out_b[x] = (row[3 * x + 0] - shift[2]) * scale[2];
    }
  }
}

}  // namespace dtcl::data::pipeline
