// Camera image pipeline (model.md §2.1, data.md §3.11): decode (at reduced
// size where libjpeg can), resize by the configured scale, photometric
// distortion (training), normalise (BGR → RGB, mean / std), pad bottom /
// right to a multiple of `pad_divisor` with 0. Plain C++ (OpenCV).
//
//   ImageOptions opt;                      // 0.5 scale, pad 32, MapTR mean/std
//   ImageGeometry g = image_geometry(1600, 900, opt);   // 800×450 → 800×480
//   std::vector<float> chw(3 * g.padded_h * g.padded_w);
//   load_image(path, opt, nullptr, chw.data(), g);      // rng = nullptr: no aug
//   Eigen::Matrix4d P = g.img_aug * model2img;          // follows the resize
//
// Errors: a missing file, a file that is not a JPEG/PNG, a truncated JPEG
// (no end-of-image marker) or a size that differs from the table's
// → dtcl::Error(kData, path, ...).
#pragma once

#include <Eigen/Core>
#include <array>
#include <random>
#include <string>
#include <vector>

namespace dtcl::data::pipeline {

struct ImageOptions {
  double scale = 0.5;
  int pad_divisor = 32;
  std::array<double, 3> mean{123.675, 116.28, 103.53};  ///< RGB
  std::array<double, 3> std{58.395, 57.12, 57.375};     ///< RGB
  bool photometric = false;  ///< apply PhotoMetricDistortion (needs an rng)
};

/// Sizes and the augmentation matrix for an image of width × height.
struct ImageGeometry {
  int width = 0, height = 0;         ///< original
  int resized_w = 0, resized_h = 0;  ///< int(w · scale), int(h · scale)
  int padded_w = 0, padded_h = 0;    ///< rounded up to pad_divisor
  /// Original pixels → output pixels: diag(scale, scale, 1, 1) (MapTR).
  Eigen::Matrix4d img_aug = Eigen::Matrix4d::Identity();
};

ImageGeometry image_geometry(int width, int height, const ImageOptions& opt);

/// The JPEG decoder's reduction (1, 2, 4 or 8) used for `scale`: the largest
/// r with 1/r >= scale (decoding at 1/r of the size costs far less).
int jpeg_reduction(double scale);

/// Decodes `path` into 8-bit BGR at 1/`reduction` size (row-major, HWC).
/// Returns the decoded width / height.
std::vector<uint8_t> decode_image(const std::string& path, int reduction, int& width, int& height);

/// Loads one camera image into `chw` (float32 [3, padded_h, padded_w],
/// normalised RGB, zero padding). `geom` must come from image_geometry() of
/// the image's real size; a decoded size that disagrees throws. `rng`
/// drives the photometric distortion when opt.photometric (nullptr = off).
void load_image(const std::string& path, const ImageOptions& opt, std::mt19937_64* rng, float* chw,
                const ImageGeometry& geom);

/// mmdet's PhotoMetricDistortion on a float BGR image in 0–255 (HWC,
/// `pixels` = width · height): brightness ±32, contrast [0.5, 1.5] before
/// or after the HSV steps, saturation [0.5, 1.5], hue ±18°, channel
/// permutation, each with p = 0.5.
void photometric_distortion(float* bgr, int width, int height, std::mt19937_64& rng);

}  // namespace dtcl::data::pipeline
