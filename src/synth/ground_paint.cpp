#include "synth/ground_paint.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "synth/synth_random.h"

namespace dtcl::synth {
namespace {

constexpr int kShift = 4;  // fixed-point bits for cv::fillPoly
constexpr double kScale = 1 << kShift;

// Pieces of a polyline between arc lengths [a, b].
std::vector<Vec2> sub_line(const std::vector<Vec2>& line, double a, double b) {
  std::vector<Vec2> out;
  double s = 0;
  for (size_t i = 0; i + 1 < line.size(); ++i) {
    const double len = (line[i + 1] - line[i]).norm();
    const double s1 = s + len;
    if (s1 >= a && s <= b && len > 0) {
      const double ta = std::clamp((a - s) / len, 0.0, 1.0),
                   tb = std::clamp((b - s) / len, 0.0, 1.0);
      const Vec2 pa = line[i] + (line[i + 1] - line[i]) * ta;
      const Vec2 pb = line[i] + (line[i + 1] - line[i]) * tb;
      if (out.empty()) out.push_back(pa);
      out.push_back(pb);
    }
    s = s1;
  }
  return out;
}

double line_length(const std::vector<Vec2>& line) {
  double s = 0;
  for (size_t i = 0; i + 1 < line.size(); ++i) s += (line[i + 1] - line[i]).norm();
  return s;
}

// The quad strip of half-width hw around a polyline, one quad per segment
// plus round-free mitre joints (segments of our lines turn by < 2°).
void fill_strip(cv::Mat& m, const std::vector<Vec2>& line, double hw, uint8_t value, double x0,
                double y0, double res) {
  auto px = [&](const Vec2& p) {
    return cv::Point(static_cast<int>(std::lround((p.x() - x0) / res * kScale)),
                     static_cast<int>(std::lround((p.y() - y0) / res * kScale)));
  };
  for (size_t i = 0; i + 1 < line.size(); ++i) {
    const Vec2 t = (line[i + 1] - line[i]).normalized();
    const Vec2 n(-t.y() * hw, t.x() * hw);
    // Extend each quad by a little along the line so consecutive quads overlap.
    const Vec2 e = t * (i + 2 < line.size() ? 0.02 : 0.0);
    const cv::Point q[4] = {px(line[i] - n), px(line[i + 1] + e - n), px(line[i + 1] + e + n),
                            px(line[i] + n)};
    cv::fillConvexPoly(m, q, 4, cv::Scalar(value), cv::LINE_8, kShift);
  }
}

void fill_ring(cv::Mat& m, const Ring& ring, uint8_t value, double x0, double y0, double res) {
  std::vector<cv::Point> pts;
  pts.reserve(ring.size());
  for (const auto& p : ring) {
    pts.emplace_back(static_cast<int>(std::lround((p.x() - x0) / res * kScale)),
                     static_cast<int>(std::lround((p.y() - y0) / res * kScale)));
  }
  const cv::Point* data = pts.data();
  const int n = static_cast<int>(pts.size());
  cv::fillPoly(m, &data, &n, 1, cv::Scalar(value), cv::LINE_8, kShift);
}

float lattice(int64_t ix, int64_t iy, uint64_t seed) {
  const uint64_t h = mix64(seed ^ (static_cast<uint64_t>(ix) * 0x9e3779b97f4a7c15ULL) ^
                           (static_cast<uint64_t>(iy) * 0xc2b2ae3d27d4eb4fULL));
  return static_cast<float>(h >> 40) / static_cast<float>(1 << 24);
}

}  // namespace

float value_noise(double x, double y, double scale, uint64_t seed) {
  const double fx = x / scale, fy = y / scale;
  const double flx = std::floor(fx), fly = std::floor(fy);
  const int64_t ix = static_cast<int64_t>(flx), iy = static_cast<int64_t>(fly);
  float tx = static_cast<float>(fx - flx), ty = static_cast<float>(fy - fly);
  tx = tx * tx * (3 - 2 * tx);
  ty = ty * ty * (3 - 2 * ty);
  const float a = lattice(ix, iy, seed), b = lattice(ix + 1, iy, seed);
  const float c = lattice(ix, iy + 1, seed), d = lattice(ix + 1, iy + 1, seed);
  return (a + (b - a) * tx) + ((c + (d - c) * tx) - (a + (b - a) * tx)) * ty;
}

Eigen::Vector3f material_colour(Material m) {
  switch (m) {
    case Material::kGrass: return {0.16f, 0.26f, 0.09f};
    case Material::kSidewalk: return {0.52f, 0.5f, 0.47f};
    case Material::kKerb: return {0.68f, 0.67f, 0.64f};
    case Material::kAsphalt: return {0.13f, 0.13f, 0.14f};
    case Material::kWhitePaint: return {0.86f, 0.86f, 0.84f};
    case Material::kYellowPaint: return {0.85f, 0.66f, 0.12f};
  }
  return {0, 0, 0};
}

GroundPaint::GroundPaint(const World& world, double x0, double y0, double x1, double y1, double res)
    : x0_(x0), y0_(y0), res_(res) {
  const int w = std::max(1, static_cast<int>(std::ceil((x1 - x0) / res)));
  const int h = std::max(1, static_cast<int>(std::ceil((y1 - y0) / res)));
  mat_ = cv::Mat(h, w, CV_8UC1, cv::Scalar(static_cast<int>(Material::kGrass)));
  auto v = [](Material m) { return static_cast<uint8_t>(m); };
  for (const auto& p : world.walkways) fill_ring(mat_, p.ring, v(Material::kSidewalk), x0, y0, res);
  for (const auto& p : world.road_segments)
    fill_ring(mat_, p.ring, v(Material::kAsphalt), x0, y0, res);
  // Kerb stones: a 0.3 m strip just outside every road boundary.
  for (const auto& c : world.curbs) {
    std::vector<Vec2> out;
    for (const auto& p : c) out.push_back(p);
    fill_strip(mat_, out, 0.15, v(Material::kKerb), x0, y0, res);
  }
  // Re-fill the road so that the kerb strip lies outside the boundary only.
  for (const auto& p : world.road_segments)
    fill_ring(mat_, p.ring, v(Material::kAsphalt), x0, y0, res);
  for (const auto& pl : world.paint) {
    const uint8_t val =
        v(pl.kind == PaintKind::kYellowSolid ? Material::kYellowPaint : Material::kWhitePaint);
    if (pl.kind == PaintKind::kWhiteDashed) {
      const double L = line_length(pl.line);
      for (double s = 0; s < L; s += pl.dash_on + pl.dash_off) {
        fill_strip(mat_, sub_line(pl.line, s, std::min(L, s + pl.dash_on)), 0.5 * pl.width, val, x0,
                   y0, res);
      }
    } else {
      fill_strip(mat_, pl.line, 0.5 * pl.width, val, x0, y0, res);
    }
  }
  for (const auto& r : world.paint_areas) fill_ring(mat_, r, v(Material::kWhitePaint), x0, y0, res);
}

Material GroundPaint::material(double x, double y) const {
  const int i = static_cast<int>(std::floor((x - x0_) / res_));
  const int j = static_cast<int>(std::floor((y - y0_) / res_));
  if (i < 0 || j < 0 || i >= mat_.cols || j >= mat_.rows) return Material::kGrass;
  return static_cast<Material>(mat_.at<uint8_t>(j, i));
}

Eigen::Vector3f GroundPaint::albedo(double x, double y, uint64_t seed) const {
  // Cell centres sit at (i + 0.5) * res; bilinear over the 4 around (x, y).
  const double fx = (x - x0_) / res_ - 0.5, fy = (y - y0_) / res_ - 0.5;
  const double flx = std::floor(fx), fly = std::floor(fy);
  const int i = static_cast<int>(flx), j = static_cast<int>(fly);
  const float tx = static_cast<float>(fx - flx), ty = static_cast<float>(fy - fly);
  auto cell = [&](int ci, int cj) {
    if (ci < 0 || cj < 0 || ci >= mat_.cols || cj >= mat_.rows) return Material::kGrass;
    return static_cast<Material>(mat_.at<uint8_t>(cj, ci));
  };
  const Material m00 = cell(i, j), m10 = cell(i + 1, j), m01 = cell(i, j + 1),
                 m11 = cell(i + 1, j + 1);
  Eigen::Vector3f c;
  if (m00 == m10 && m00 == m01 && m00 == m11) {
    c = material_colour(m00);
  } else {
    c = (material_colour(m00) * (1 - tx) + material_colour(m10) * tx) * (1 - ty) +
        (material_colour(m01) * (1 - tx) + material_colour(m11) * tx) * ty;
  }
  // Texture: two octaves of value noise, stronger on grass.
  const Material dom = tx < 0.5f ? (ty < 0.5f ? m00 : m01) : (ty < 0.5f ? m10 : m11);
  const float n1 = value_noise(x, y, 0.6, seed), n2 = value_noise(x, y, 0.11, seed ^ 0x1234);
  float amp = 0.12f;
  if (dom == Material::kGrass) amp = 0.35f;
  if (dom == Material::kWhitePaint || dom == Material::kYellowPaint) amp = 0.08f;
  const float t = 1.0f + amp * ((n1 - 0.5f) + 0.6f * (n2 - 0.5f));
  c *= t;
  if (dom == Material::kGrass) c.y() *= 0.9f + 0.25f * value_noise(x, y, 2.5, seed ^ 0x77);
  return c;
}

std::vector<Vec2> paint_sample_points(const World& world, double spacing) {
  std::vector<Vec2> out;
  for (const auto& pl : world.paint) {
    const double L = line_length(pl.line);
    if (pl.kind == PaintKind::kWhiteDashed) {
      for (double s = 0; s + pl.dash_on <= L; s += pl.dash_on + pl.dash_off) {
        out.push_back(sub_line(pl.line, s + 0.5 * pl.dash_on, s + 0.5 * pl.dash_on).front());
      }
    } else {
      for (double s = 0.5 * spacing; s < L; s += spacing)
        out.push_back(sub_line(pl.line, s, s).front());
    }
  }
  return out;
}

GroundPaint paint_around(const World& world, const std::vector<Pose3>& poses, double margin) {
  double x0 = 1e30, y0 = 1e30, x1 = -1e30, y1 = -1e30;
  for (const Pose3& p : poses) {
    x0 = std::min(x0, p.translation.x());
    y0 = std::min(y0, p.translation.y());
    x1 = std::max(x1, p.translation.x());
    y1 = std::max(y1, p.translation.y());
  }
  return GroundPaint(world, x0 - margin, y0 - margin, x1 + margin, y1 + margin);
}

}  // namespace dtcl::synth
