#include "synth/scene_plan.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>

#include "synth/synth_random.h"

namespace dtcl::synth {

void Track::build(const World& world, double s_max) {
  const GridLine& g = world.lines[line];
  s_table.assign(1, 0.0);
  Vec2 prev = g.point(u_start, d);
  while (s_table.back() < s_max) {
    const double u = u_start + dir * kStep * static_cast<double>(s_table.size());
    const Vec2 p = g.point(u, d);
    s_table.push_back(s_table.back() + (p - prev).norm());
    prev = p;
  }
}

double Track::arc(double t) const { return s0 + v0 * t + (va / w) * (1.0 - std::cos(w * t)); }

double Track::u_at(double s) const {
  if (s <= 0.0 || s_table.size() < 2) {
    return u_start + dir * s;  // before the table (or standing): straight extrapolation
  }
  const auto it = std::lower_bound(s_table.begin(), s_table.end(), s);
  if (it == s_table.end()) {
    return u_start + dir * (kStep * static_cast<double>(s_table.size() - 1) + (s - s_table.back()));
  }
  const size_t k = static_cast<size_t>(it - s_table.begin());
  if (k == 0) return u_start;
  const double a = s_table[k - 1], b = s_table[k];
  const double f = b > a ? (s - a) / (b - a) : 0.0;
  return u_start + dir * kStep * (static_cast<double>(k - 1) + f);
}

void Track::state(const World& world, double t, Vec2* p, double* yaw) const {
  const GridLine& g = world.lines[line];
  const double u = u_at(arc(t));
  *p = g.point(u, d);
  const Vec2 tan = g.tangent(u) * dir;
  *yaw = std::atan2(tan.y(), tan.x());
}

Pose3 Track::pose(const World& world, double t) const {
  Vec2 p;
  double yaw = 0;
  state(world, t, &p, &yaw);
  Pose3 out;
  out.rotation = Eigen::Quaterniond(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()));
  out.translation = Eigen::Vector3d(p.x(), p.y(), 0.0);
  return out;
}

namespace {

// Lateral offset of lane k (0 = innermost) for traffic moving in `dir`
// (right-hand traffic: +u traffic uses the d < 0 side).
double lane_offset(const GridLine& g, int k, double dir) {
  return -dir * (0.5 * g.median + (k + 0.5) * g.lane_width);
}

void random_body(SynthRng& rng, Vehicle* v) {
  static const double kColours[][3] = {{0.85, 0.85, 0.87}, {0.08, 0.08, 0.09}, {0.55, 0.56, 0.6},
                                       {0.62, 0.1, 0.08},  {0.1, 0.2, 0.5},    {0.75, 0.7, 0.55},
                                       {0.2, 0.35, 0.25}};
  const int c = rng.integer(0, 6);
  v->r = kColours[c][0];
  v->g = kColours[c][1];
  v->b = kColours[c][2];
  v->truck = rng.chance(0.15);
  if (v->truck) {
    v->length = rng.uniform(6.5, 9.0);
    v->width = rng.uniform(2.3, 2.5);
    v->height = rng.uniform(2.8, 3.4);
  } else {
    v->length = rng.uniform(4.1, 4.9);
    v->width = rng.uniform(1.75, 1.95);
    v->height = rng.uniform(1.4, 1.75);
  }
}

// The ego's lane: a grid line, a direction, the intersection it drives
// towards and a lane of its direction.
struct EgoLane {
  int line = 0;
  double dir = 1.0;
  double u_node = 0.0;
  int lane = 0;
};

EgoLane choose_ego_lane(const World& world, SynthRng& rng) {
  const int n = static_cast<int>(world.xs.size());
  EgoLane e;
  e.line = rng.integer(0, 2 * n - 1);
  const GridLine& g = world.lines[e.line];
  e.dir = rng.chance(0.5) ? 1.0 : -1.0;
  const std::vector<double>& nodes = g.vertical ? world.ys : world.xs;
  e.u_node = nodes[rng.integer(0, n - 1)];
  e.lane = rng.integer(0, g.lanes - 1);
  return e;
}

void plan_ego(const World& world, SynthRng& rng, const EgoLane& e, double duration, Track& ego) {
  ego.line = e.line;
  ego.dir = e.dir;
  ego.d = lane_offset(world.lines[e.line], e.lane, e.dir);
  ego.u_start = e.u_node - e.dir * rng.uniform(12.0, 30.0);
  ego.v0 = rng.uniform(5.0, 11.0);
  ego.va = rng.uniform(0.0, 1.0);
  ego.w = rng.uniform(0.3, 0.8);
  ego.build(world, ego.arc(duration) + 40.0);
}

// Lead car in the ego lane, keeping its gap.
void add_lead_car(const World& world, SynthRng& rng, double duration, ScenePlan& sc) {
  if (!rng.chance(0.6)) return;
  Vehicle v;
  random_body(rng, &v);
  v.track = sc.ego;
  v.track.s0 = rng.uniform(11.0, 20.0) + 0.5 * v.length;
  v.track.build(world, v.track.arc(duration) + 5.0);
  sc.vehicles.push_back(v);
}

// Oncoming traffic, spaced so that it never overlaps.
void add_oncoming_cars(const World& world, SynthRng& rng, const EgoLane& e, double duration,
                       ScenePlan& sc) {
  const GridLine& g = world.lines[e.line];
  const int oncoming = rng.integer(1, 3);
  const double v_on = rng.uniform(6.0, 12.0);
  for (int q = 0; q < oncoming; ++q) {
    Vehicle v;
    random_body(rng, &v);
    v.track.line = e.line;
    v.track.dir = -e.dir;
    v.track.d = lane_offset(g, rng.integer(0, g.lanes - 1), -e.dir);
    v.track.u_start = sc.ego.u_start + e.dir * (25.0 + 24.0 * q + rng.uniform(0.0, 6.0));
    v.track.v0 = v_on;
    v.track.va = 0.0;
    v.track.build(world, v.track.arc(duration) + 5.0);
    sc.vehicles.push_back(v);
  }
}

// A car in a neighbouring lane of the ego's direction.
void add_neighbour_car(const World& world, SynthRng& rng, const EgoLane& e, double duration,
                       ScenePlan& sc) {
  const GridLine& g = world.lines[e.line];
  if (g.lanes < 2 || !rng.chance(0.7)) return;
  Vehicle v;
  random_body(rng, &v);
  v.track = sc.ego;
  v.track.d = lane_offset(g, e.lane == 0 ? 1 : e.lane - 1, e.dir);
  v.track.s0 = rng.uniform(-12.0, 25.0);
  v.track.v0 = sc.ego.v0 + rng.uniform(-1.5, 1.5);
  v.track.build(world, std::max(0.0, v.track.arc(duration)) + 5.0);
  sc.vehicles.push_back(v);
}

// Cars waiting at the crossing road's stop lines.
void add_waiting_cars(const World& world, SynthRng& rng, const EgoLane& e, ScenePlan& sc) {
  const int n = static_cast<int>(world.xs.size());
  const GridLine& g = world.lines[e.line];
  const std::vector<double>& nodes = g.vertical ? world.ys : world.xs;
  int node_index = 0;
  for (int k = 0; k < n; ++k) {
    if (nodes[k] == e.u_node) node_index = k;
  }
  const int cross = g.vertical ? world.row(node_index) : world.col(node_index);
  const GridLine& c = world.lines[cross];
  // The ego's line crosses the crossing line at axis coordinate g.pos.
  const double u_here = g.pos;
  for (double cdir : {1.0, -1.0}) {
    if (!rng.chance(0.6)) continue;
    Vehicle v;
    random_body(rng, &v);
    v.moving = false;
    v.track.line = cross;
    v.track.dir = cdir;
    v.track.d = lane_offset(c, rng.integer(0, c.lanes - 1), cdir);
    v.track.u_start = u_here - cdir * (g.half_width() + 6.5 + 0.5 * v.length);
    v.track.v0 = 0.0;
    sc.vehicles.push_back(v);
  }
}

}  // namespace

// The parts draw from one stream in this order (ego, lead, oncoming,
// neighbour, waiting cars, light): reordering them changes every scene.
ScenePlan plan_scene(const World& world, uint64_t seed, int index, int num_frames) {
  SynthRng rng(mix(seed, 0x5ce7e, index));
  ScenePlan sc;
  sc.index = index;
  char name[32];
  std::snprintf(name, sizeof(name), "scene-%04d", index + 1);
  sc.name = name;
  sc.num_frames = num_frames;
  sc.t0_us = 1600000000000000LL + static_cast<int64_t>(index) * 120000000LL;
  sc.seed = mix(seed, 0x7e57, index);
  const double duration = (num_frames - 1) * kKeyFramePeriod + 0.2;

  const EgoLane e = choose_ego_lane(world, rng);
  plan_ego(world, rng, e, duration, sc.ego);
  add_lead_car(world, rng, duration, sc);
  add_oncoming_cars(world, rng, e, duration, sc);
  add_neighbour_car(world, rng, e, duration, sc);
  add_waiting_cars(world, rng, e, sc);

  sc.exposure = rng.uniform(0.8, 1.15);
  sc.sun_azimuth = rng.uniform(-3.14159, 3.14159);
  sc.sun_elevation = rng.uniform(0.35, 1.2);
  sc.sky_tint = rng.uniform(-1.0, 1.0);
  return sc;
}

}  // namespace dtcl::synth
