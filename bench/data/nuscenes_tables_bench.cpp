// nuScenes table parsing on a trainval-sized synthetic table set (850
// scenes, ~34k samples, DTCL_BENCH_SD_ROWS sample_data + ego_pose rows,
// default 2.6M as in v1.0-trainval) and MapTR GT extraction per sample on
// a synthetic city map (a 2 km road grid with dividers and crossings).
//
//   ninja -C build-nusc dtcl_bench_data
//   build-nusc/bin/dtcl_bench_data --benchmark_filter='Nuscenes'
// Counters: peak_rss_MB = the process' peak resident memory after parsing.
#include <benchmark/benchmark.h>
#include <sys/resource.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <random>
#include <sstream>
#include <string>

#include "data/map/nusc_map.h"
#include "data/nuscenes/nuscenes_db.h"

namespace {

std::string tok(const char* kind, long i) {
  char b[64];
  std::snprintf(b, sizeof b, "%s%026ld", kind, i);  // 32 characters like nuScenes
  return b;
}

// Writes the seven tables; sample_data rows are 12 key frames per sample
// (6 cameras, LIDAR_TOP, 5 radars) plus sweeps up to `sd_rows`.
std::string write_tables(long sd_rows) {
  const std::string root =
      std::filesystem::temp_directory_path().string() + "/dtcl_bench_nusc_tables";
  const std::string dir = root + "/v1.0-trainval";
  if (std::filesystem::exists(dir + "/done")) return root;
  std::filesystem::create_directories(dir);
  const int scenes = 850, per_scene = 40, channels = 12;
  const long samples = scenes * per_scene;
  FILE* f = std::fopen((dir + "/sensor.json").c_str(), "w");
  std::fprintf(f, "[");
  for (int c = 0; c < channels; ++c)
    std::fprintf(f, "%s{\"token\":\"%s\",\"channel\":\"CH%d\",\"modality\":\"camera\"}",
                 c ? "," : "", tok("sensor", c).c_str(), c);
  std::fprintf(f, "]");
  std::fclose(f);
  f = std::fopen((dir + "/calibrated_sensor.json").c_str(), "w");
  std::fprintf(f, "[");
  for (int c = 0; c < channels; ++c)
    std::fprintf(f,
                 "%s{\"token\":\"%s\",\"sensor_token\":\"%s\",\"translation\":[1.0,0.0,1.5],"
                 "\"rotation\":[0.5,-0.5,0.5,-0.5],\"camera_intrinsic\":[[1266.4,0.0,816.3],"
                 "[0.0,1266.4,491.5],[0.0,0.0,1.0]]}",
                 c ? "," : "", tok("calib", c).c_str(), tok("sensor", c).c_str());
  std::fprintf(f, "]");
  std::fclose(f);
  f = std::fopen((dir + "/log.json").c_str(), "w");
  std::fprintf(f,
               "[{\"token\":\"%s\",\"logfile\":\"x\",\"vehicle\":\"n015\",\"date_captured\":"
               "\"2018-07-24\",\"location\":\"boston-seaport\"}]",
               tok("log", 0).c_str());
  std::fclose(f);
  f = std::fopen((dir + "/scene.json").c_str(), "w");
  std::fprintf(f, "[");
  for (int s = 0; s < scenes; ++s)
    std::fprintf(
        f,
        "%s{\"token\":\"%s\",\"log_token\":\"%s\",\"nbr_samples\":%d,\"first_sample_token\":"
        "\"%s\",\"last_sample_token\":\"%s\",\"name\":\"scene-%04d\",\"description\":\"x\"}",
        s ? "," : "", tok("scene", s).c_str(), tok("log", 0).c_str(), per_scene,
        tok("sample", s * per_scene).c_str(), tok("sample", s * per_scene + per_scene - 1).c_str(),
        s + 1);
  std::fprintf(f, "]");
  std::fclose(f);
  f = std::fopen((dir + "/sample.json").c_str(), "w");
  std::fprintf(f, "[");
  for (long i = 0; i < samples; ++i) {
    const long s = i / per_scene, k = i % per_scene;
    std::fprintf(f,
                 "%s{\"token\":\"%s\",\"timestamp\":%ld,\"prev\":\"%s\",\"next\":\"%s\",\"scene_"
                 "token\":\"%s\"}",
                 i ? "," : "", tok("sample", i).c_str(), 1531883530000000L + i * 500000L,
                 k ? tok("sample", i - 1).c_str() : "",
                 k + 1 < per_scene ? tok("sample", i + 1).c_str() : "", tok("scene", s).c_str());
  }
  std::fprintf(f, "]");
  std::fclose(f);
  FILE* e = std::fopen((dir + "/ego_pose.json").c_str(), "w");
  f = std::fopen((dir + "/sample_data.json").c_str(), "w");
  std::fprintf(e, "[");
  std::fprintf(f, "[");
  for (long r = 0; r < sd_rows; ++r) {
    const long sample = r < samples * channels ? r / channels : r % samples;
    const bool key = r < samples * channels;
    const long ts = 1531883530000000L + r * 50000L;
    std::fprintf(e,
                 "%s{\"token\":\"%s\",\"timestamp\":%ld,\"rotation\":[0.5720320396729045,-0."
                 "0016977771610471074,"
                 "0.011798001930183783,-0.8201446642457809],\"translation\":[411.3039349319818,"
                 "1180.8903791765097,0.0]}",
                 r ? "," : "", tok("ego", r).c_str(), ts);
    std::fprintf(f,
                 "%s{\"token\":\"%s\",\"sample_token\":\"%s\",\"ego_pose_token\":\"%s\","
                 "\"calibrated_sensor_token\":"
                 "\"%s\",\"timestamp\":%ld,\"fileformat\":\"jpg\",\"is_key_frame\":%s,\"height\":"
                 "900,\"width\":1600,"
                 "\"filename\":\"%s/CH%ld/"
                 "n015-2018-07-24-11-22-45+0800__CH%ld__%ld.jpg\",\"prev\":\"%s\",\"next\":\"%s\"}",
                 r ? "," : "", tok("sd", r).c_str(), tok("sample", sample).c_str(),
                 tok("ego", r).c_str(), tok("calib", r % channels).c_str(), ts,
                 key ? "true" : "false", key ? "samples" : "sweeps", r % channels, r % channels, ts,
                 r ? tok("sd", r - 1).c_str() : "", tok("sd", r + 1).c_str());
  }
  std::fprintf(e, "]");
  std::fprintf(f, "]");
  std::fclose(e);
  std::fclose(f);
  std::fclose(std::fopen((dir + "/done").c_str(), "w"));
  return root;
}

void BM_NuscenesParseTrainvalTables(benchmark::State& state) {
  const char* env = std::getenv("DTCL_BENCH_SD_ROWS");
  const long rows = env ? std::atol(env) : 2600000L;
  const std::string root = write_tables(rows);
  size_t n = 0;
  for (auto _ : state) {
    auto db = dtcl::data::nusc::NuScenesDb::load(root, "v1.0-trainval");
    n = db.sample_data().size();
    benchmark::DoNotOptimize(n);
  }
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);
  state.counters["sample_data_rows"] = static_cast<double>(n);
  state.counters["samples"] = 34000;
  state.counters["peak_rss_MB"] = static_cast<double>(ru.ru_maxrss) / 1024.0;
}
// CPU time of both parse threads, not only the calling one.
BENCHMARK(BM_NuscenesParseTrainvalTables)
    ->Unit(benchmark::kSecond)
    ->Iterations(1)
    ->MeasureProcessCPUTime();

// A 2 km × 2 km city: a road every 50 m in x and y (10 m wide road
// segments, one lane polygon each side), a lane divider along each road
// and a ped crossing at every intersection.
std::string city_map() {
  std::ostringstream nodes, lines, polys, rs, lane, ld, pc;
  int n = 0, l = 0, p = 0;
  auto node = [&](double x, double y) {
    const std::string t = "n" + std::to_string(n++);
    nodes << (n > 1 ? "," : "") << "{\"token\":\"" << t << "\",\"x\":" << x << ",\"y\":" << y
          << "}";
    return t;
  };
  auto poly = [&](std::ostringstream& layer, double x0, double y0, double x1, double y1) {
    const std::string a = node(x0, y0), b = node(x1, y0), c = node(x1, y1), d = node(x0, y1);
    const std::string t = "p" + std::to_string(p++);
    polys << (p > 1 ? "," : "") << "{\"token\":\"" << t << "\",\"exterior_node_tokens\":[\"" << a
          << "\",\"" << b << "\",\"" << c << "\",\"" << d << "\"],\"holes\":[]}";
    layer << (layer.tellp() > 0 ? "," : "") << "{\"token\":\"r" << t << "\",\"polygon_token\":\""
          << t << "\"}";
  };
  auto line = [&](double x0, double y0, double x1, double y1) {
    std::string s;
    for (int k = 0; k <= 10; ++k) {
      const std::string t = node(x0 + (x1 - x0) * k / 10, y0 + (y1 - y0) * k / 10);
      s += (k ? ",\"" : "\"") + t + "\"";
    }
    const std::string t = "l" + std::to_string(l++);
    lines << (l > 1 ? "," : "") << "{\"token\":\"" << t << "\",\"node_tokens\":[" << s << "]}";
    ld << (ld.tellp() > 0 ? "," : "") << "{\"token\":\"r" << t << "\",\"line_token\":\"" << t
       << "\"}";
  };
  for (int i = 0; i < 40; ++i)
    for (int j = 0; j < 40; ++j) {
      const double x = 50.0 * i, y = 50.0 * j;
      poly(rs, x - 5, y + 5, x + 5, y + 45);  // road along y
      poly(rs, x + 5, y - 5, x + 45, y + 5);  // road along x
      poly(lane, x - 5, y + 5, x, y + 45);
      poly(lane, x, y + 5, x + 5, y + 45);
      poly(rs, x - 5, y - 5, x + 5, y + 5);  // intersection
      poly(pc, x - 5, y + 5, x + 5, y + 9);  // crossing
      line(x, y + 5, x, y + 45);
      line(x + 5, y, x + 45, y);
    }
  std::ostringstream o;
  o << "{\"version\":\"1.3\",\"canvas_edge\":[2000,2000],\"node\":[" << nodes.str()
    << "],\"line\":[" << lines.str() << "],\"polygon\":[" << polys.str()
    << "],\"road_divider\":[],\"lane_divider\":[" << ld.str() << "],\"ped_crossing\":[" << pc.str()
    << "],\"road_segment\":[" << rs.str() << "],\"lane\":[" << lane.str() << "]}";
  return o.str();
}

void BM_NuscenesGtPerSample(benchmark::State& state) {
  static const dtcl::data::map::NuscMap m = dtcl::data::map::NuscMap::parse(city_map(), "city");
  std::mt19937_64 rng(0);
  std::uniform_real_distribution<double> pos(100.0, 1900.0), ang(-180.0, 180.0);
  dtcl::data::map::MapGtOptions opt;
  size_t inst = 0;
  for (auto _ : state) {
    auto gt = m.extract_gt(pos(rng), pos(rng), ang(rng), opt);
    inst += gt.size();
    benchmark::DoNotOptimize(gt);
  }
  state.counters["instances_per_sample"] =
      static_cast<double>(inst) / static_cast<double>(state.iterations());
  state.counters["map_records"] = static_cast<double>(
      m.num_records(0) + m.num_records(1) + m.num_records(2) + m.num_records(3) + m.num_records(4));
}
BENCHMARK(BM_NuscenesGtPerSample)->Unit(benchmark::kMillisecond);

}  // namespace
