#include "synth/renderer.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "synth/synth_random.h"

namespace dtcl::synth {
namespace {

constexpr double kPi = 3.14159265358979323846;

Eigen::Vector3d sun_direction(const ScenePlan& sc) {
  const double ce = std::cos(sc.sun_elevation);
  return {ce * std::cos(sc.sun_azimuth), ce * std::sin(sc.sun_azimuth), std::sin(sc.sun_elevation)};
}

Eigen::Vector3f sky_colour(const ScenePlan& sc, const Eigen::Vector3d& dir) {
  const double e = std::asin(std::clamp(dir.z() / dir.norm(), -1.0, 1.0));
  const float t = static_cast<float>(std::sqrt(std::max(0.0, e) / (0.5 * kPi)));
  const float tint = static_cast<float>(0.5 * (sc.sky_tint + 1.0));
  const Eigen::Vector3f horizon(0.78f, 0.82f, 0.86f);
  const Eigen::Vector3f zenith =
      Eigen::Vector3f(0.55f, 0.6f, 0.66f) * (1 - tint) + Eigen::Vector3f(0.2f, 0.38f, 0.75f) * tint;
  return horizon * (1 - t) + zenith * t;
}

float hash_unit(uint64_t h) {
  return static_cast<float>(mix64(h) >> 40) / static_cast<float>(1 << 24);
}

// A box with its yaw's cosine and sine, computed once per image or sweep.
struct PreparedBox {
  const Box* box;
  double c, s;
  double reach;  // radius of a circle around the footprint
};

std::vector<PreparedBox> prepare(const std::vector<Box>& boxes) {
  std::vector<PreparedBox> out;
  out.reserve(boxes.size());
  for (const auto& b : boxes) {
    out.push_back(
        {&b, std::cos(b.yaw), std::sin(b.yaw), 0.5 * std::hypot(b.length, b.width) + 0.2});
  }
  return out;
}

RayHit cast(const Eigen::Vector3d& o, const Eigen::Vector3d& d,
            const std::vector<PreparedBox>& boxes);

// Is the ground point (x, y) in the shadow of a box (sun from `sun`)?
// March toward the sun to half the box height: the shadow of the box's
// middle, a good-enough proxy for a box on flat ground.
bool in_shadow(const std::vector<PreparedBox>& boxes, const Eigen::Vector3d& sun, double x,
               double y) {
  for (const auto& pb : boxes) {
    const Box& b = *pb.box;
    const double k = 0.5 * b.height / std::max(0.2, sun.z());
    const double px = x + sun.x() * k - b.centre.x(), py = y + sun.y() * k - b.centre.y();
    if (std::abs(px) > pb.reach || std::abs(py) > pb.reach) continue;
    const double lx = pb.c * px + pb.s * py, ly = -pb.s * px + pb.c * py;
    if (std::abs(lx) < 0.5 * b.length + 0.15 && std::abs(ly) < 0.5 * b.width + 0.15) return true;
  }
  return false;
}

// sRGB-like gamma 1/2.2 of a linear value in [0, 1], from a table.
struct GammaTable {
  static constexpr int kSize = 4096;
  float v[kSize + 1];
  GammaTable() {
    for (int i = 0; i <= kSize; ++i)
      v[i] = 255.0f * std::pow(static_cast<float>(i) / kSize, 1.0f / 2.2f);
  }
  float operator()(float lin) const {
    const float x = std::clamp(lin, 0.0f, 1.0f) * kSize;
    const int i = std::min(static_cast<int>(x), kSize - 1);
    const float t = x - static_cast<float>(i);
    return v[i] + (v[i + 1] - v[i]) * t;
  }
};

}  // namespace

std::vector<Box> boxes_at(const World& world, const ScenePlan& scene, double t) {
  std::vector<Box> out;
  out.reserve(scene.vehicles.size());
  for (const auto& v : scene.vehicles) {
    Box b;
    v.track.state(world, t, &b.centre, &b.yaw);
    b.length = v.length;
    b.width = v.width;
    b.height = v.height;
    b.colour =
        Eigen::Vector3f(static_cast<float>(v.r), static_cast<float>(v.g), static_cast<float>(v.b));
    out.push_back(b);
  }
  return out;
}

RayHit cast_ray(const Eigen::Vector3d& o, const Eigen::Vector3d& d, const std::vector<Box>& boxes) {
  return cast(o, d, prepare(boxes));
}

namespace {

RayHit cast(const Eigen::Vector3d& o, const Eigen::Vector3d& d,
            const std::vector<PreparedBox>& boxes) {
  RayHit hit;
  double best = std::numeric_limits<double>::infinity();
  if (d.z() < -1e-9 && o.z() > 0) {
    best = -o.z() / d.z();
    hit.kind = RayHit::kGround;
    hit.t = best;
    hit.normal = Eigen::Vector3d::UnitZ();
  }
  for (size_t i = 0; i < boxes.size(); ++i) {
    const Box& b = *boxes[i].box;
    const double c = boxes[i].c, s = boxes[i].s;
    // Ray in the box frame (x along the length, z up from the ground).
    const double ox = o.x() - b.centre.x(), oy = o.y() - b.centre.y();
    const double lo[3] = {c * ox + s * oy, -s * ox + c * oy, o.z()};
    const double ld[3] = {c * d.x() + s * d.y(), -s * d.x() + c * d.y(), d.z()};
    const double lmin[3] = {-0.5 * b.length, -0.5 * b.width, 0.0};
    const double lmax[3] = {0.5 * b.length, 0.5 * b.width, b.height};
    double t0 = 1e-6, t1 = best;
    int axis = -1;
    double sign = 0;
    bool miss = false;
    for (int a = 0; a < 3 && !miss; ++a) {
      if (std::abs(ld[a]) < 1e-12) {
        if (lo[a] < lmin[a] || lo[a] > lmax[a]) miss = true;
        continue;
      }
      double ta = (lmin[a] - lo[a]) / ld[a], tb = (lmax[a] - lo[a]) / ld[a];
      double sg = -1;
      if (ta > tb) {
        std::swap(ta, tb);
        sg = 1;
      }
      if (ta > t0) {
        t0 = ta;
        axis = a;
        sign = sg;
      }
      t1 = std::min(t1, tb);
      if (t0 > t1) miss = true;
    }
    if (miss || axis < 0 || t0 >= best) continue;
    best = t0;
    hit.kind = RayHit::kBox;
    hit.t = t0;
    hit.box = static_cast<int>(i);
    Eigen::Vector3d n_local = Eigen::Vector3d::Zero();
    n_local[axis] = sign;
    hit.normal = Eigen::Vector3d(c * n_local.x() - s * n_local.y(),
                                 s * n_local.x() + c * n_local.y(), n_local.z());
  }
  if (hit.kind != RayHit::kSky) hit.point = o + d * hit.t;
  return hit;
}

}  // namespace

cv::Mat render_camera(const GroundPaint& paint, const ScenePlan& scene, const RigCamera& cam,
                      const Pose3& cam2global, const std::vector<Box>& boxes, int frame,
                      int cam_index) {
  const int W = cam.width, H = cam.height;
  cv::Mat img(H, W, CV_8UC3);
  const Eigen::Matrix3d R = cam2global.rotation.toRotationMatrix();
  const Eigen::Vector3d o = cam2global.translation;
  const double fx = cam.K(0, 0), fy = cam.K(1, 1), cx = cam.K(0, 2), cy = cam.K(1, 2);
  const Eigen::Vector3d sun = sun_direction(scene);
  const float sun_ground = static_cast<float>(0.55 * std::max(0.0, sun.z()));
  const Eigen::Vector3f horizon = sky_colour(scene, Eigen::Vector3d(1, 0, 0));
  // Exposure: the scene's level, a slow drift over frames and a per-camera
  // auto-exposure difference.
  const double drift =
      1.0 + 0.08 * std::sin(0.9 * frame + 2.0 * hash_unit(mix(scene.seed, 0xe7)) * kPi);
  const double cam_gain = 0.94 + 0.12 * hash_unit(mix(scene.seed, 0xca, cam_index));
  const float gain = static_cast<float>(scene.exposure * drift * cam_gain);
  const uint64_t noise_seed = mix(scene.seed, 0x401, frame, cam_index);
  const uint64_t tex_seed = mix(scene.seed, 0x7e7);
  const double r2max = 0.25 * (W * W + H * H);
  const std::vector<PreparedBox> pboxes = prepare(boxes);
  static const GammaTable gamma;
  for (int v = 0; v < H; ++v) {
    auto* row = img.ptr<cv::Vec3b>(v);
    for (int u = 0; u < W; ++u) {
      const Eigen::Vector3d d = R * Eigen::Vector3d((u - cx) / fx, (v - cy) / fy, 1.0);
      const RayHit hit = cast(o, d, pboxes);
      Eigen::Vector3f c;
      if (hit.kind == RayHit::kSky) {
        c = sky_colour(scene, d);
      } else if (hit.kind == RayHit::kGround) {
        c = paint.albedo(hit.point.x(), hit.point.y(), tex_seed);
        const bool shadow = in_shadow(pboxes, sun, hit.point.x(), hit.point.y());
        c *= 0.5f + (shadow ? 0.1f * sun_ground : sun_ground);
        const float dist = static_cast<float>(hit.t * d.norm());
        const float haze = 1.0f - std::exp(-dist / 260.0f);
        c = c * (1 - haze) + horizon * 0.9f * haze;
      } else {
        const Box& b = boxes[hit.box];
        const double zrel = hit.point.z() / b.height;
        Eigen::Vector3f albedo = b.colour;
        if (hit.normal.z() < 0.5) {
          if (zrel > 0.58 && zrel < 0.93) albedo = Eigen::Vector3f(0.06f, 0.08f, 0.1f);  // glass
          if (zrel < 0.22) albedo = Eigen::Vector3f(0.04f, 0.04f, 0.04f);                // wheels
        }
        const float lambert = static_cast<float>(std::max(0.0, hit.normal.dot(sun)));
        c = albedo * (0.4f + 0.6f * lambert);
      }
      const double du = u - 0.5 * W, dv = v - 0.5 * H;
      const float vignette = static_cast<float>(1.0 - 0.22 * (du * du + dv * dv) / r2max);
      c *= gain * vignette;
      // Sensor noise: a triangular distribution (sum of two uniforms) per
      // channel, all six 10-bit uniforms from one hash of the pixel.
      const uint64_t pix =
          mix64(noise_seed ^ (static_cast<uint64_t>(v) * 65536u + static_cast<uint64_t>(u)));
      for (int k = 0; k < 3; ++k) {
        const float n1 = static_cast<float>((pix >> (20 * k)) & 1023) / 1023.0f;
        const float n2 = static_cast<float>((pix >> (20 * k + 10)) & 1023) / 1023.0f;
        const float s = gamma(c[k]) + 2.2f * (n1 + n2 - 1.0f);
        row[u][2 - k] = static_cast<uint8_t>(std::clamp(std::lround(s), 0L, 255L));
      }
    }
  }
  return img;
}

std::vector<float> sample_lidar(const GroundPaint& paint, const Pose3& lidar2global,
                                const std::vector<Box>& boxes, int azimuth_steps, uint64_t seed) {
  std::vector<float> out;
  out.reserve(static_cast<size_t>(32) * azimuth_steps * 5 / 2);
  const Eigen::Matrix3d R = lidar2global.rotation.toRotationMatrix();
  const Eigen::Vector3d o = lidar2global.translation;
  constexpr double kDeg = kPi / 180.0;
  const std::vector<PreparedBox> pboxes = prepare(boxes);
  for (int ring = 0; ring < 32; ++ring) {
    const double el = (-30.67 + ring * (41.34 / 31.0)) * kDeg;
    for (int a = 0; a < azimuth_steps; ++a) {
      const double az = 2.0 * kPi * a / azimuth_steps;
      const Eigen::Vector3d dl(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az),
                               std::sin(el));
      const RayHit hit = cast(o, R * dl, pboxes);
      if (hit.kind == RayHit::kSky || hit.t < 1.0 || hit.t > 70.0) continue;
      const uint64_t h = mix(seed, static_cast<uint64_t>(ring), static_cast<uint64_t>(a));
      const double range = hit.t + 0.01 * (hash_unit(h) + hash_unit(h + 1) - 1.0);
      float intensity = 40.0f;
      if (hit.kind == RayHit::kGround) {
        switch (paint.material(hit.point.x(), hit.point.y())) {
          case Material::kWhitePaint:
          case Material::kYellowPaint: intensity = 70.0f; break;
          case Material::kAsphalt: intensity = 7.0f; break;
          case Material::kGrass: intensity = 18.0f; break;
          default: intensity = 28.0f; break;
        }
      }
      intensity = std::round(intensity * (0.8f + 0.4f * hash_unit(h + 2)));
      const Eigen::Vector3d p = dl * range;
      out.insert(out.end(), {static_cast<float>(p.x()), static_cast<float>(p.y()),
                             static_cast<float>(p.z()), intensity, static_cast<float>(ring)});
    }
  }
  return out;
}

}  // namespace dtcl::synth
