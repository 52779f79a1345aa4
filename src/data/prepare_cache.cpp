#include "data/prepare_cache.h"

#include <algorithm>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/hash.h"
#include "core/io/atomic_file.h"
#include "data/av2/av2_dataset.h"
#include "data/nuscenes/nuscenes_dataset.h"

namespace dtcl::data {
namespace fs = std::filesystem;

namespace {

void hash_nuscenes(Hasher& h, const DataConfig& cfg, const std::string& split) {
  for (const std::string& s :
       nusc::split_scenes(cfg.splits_file, split, cfg.version, cfg.split_scheme))
    h.update(s).update(",");
  for (const char* t : {"scene", "sample", "sample_data", "calibrated_sensor", "ego_pose", "log"}) {
    std::error_code ec;
    const auto size = fs::file_size(cfg.root + "/" + cfg.version + "/" + t + ".json", ec);
    h.update_pod(ec ? uint64_t{0} : static_cast<uint64_t>(size));
  }
}

// What decides an Argoverse 2 split's frames and their GT (Av2Dataset).
void hash_av2(Hasher& h, const DataConfig& cfg, const std::string& split) {
  std::vector<std::string> logs;
  if (cfg.splits_file.empty()) {
    for (const auto& e : fs::directory_iterator(av2::split_dir(cfg.root, split)))
      if (e.is_directory()) logs.push_back(e.path().filename().string());
    std::sort(logs.begin(), logs.end());
  } else {
    // The listed logs, wherever they are under the root; the scheme picks the list.
    h.update(cfg.split_scheme == SplitScheme::kGeographic ? "geographic|" : "listed|");
    for (const std::string& d : av2::split_log_dirs(cfg, split))
      logs.push_back(fs::path(d).filename().string());
  }
  for (const std::string& l : logs) h.update(l).update(",");
  h.update_pod(split == cfg.train_split ? cfg.av2.train_interval : cfg.av2.val_interval);
  h.update_pod(cfg.av2.sync_tolerance_ms);
  h.update_pod(cfg.av2.exclude_failed_logs);
  h.update(cfg.av2.gt_rules).update("|");
}

}  // namespace

PrepareCache::PrepareCache(const DataConfig& cfg, const std::string& split) {
  const bool nusc = cfg.dataset == DatasetKind::kNuScenes;
  const std::string kind = nusc ? "nuscenes" : "av2";
  const std::string base = cfg.cache_dir.empty() ? cfg.root + "/.dtcl_cache" : cfg.cache_dir;
  dir_ = base + "/" + kind + "-" + split;
  Hasher h;
  h.update(kind).update("|").update(cfg.version).update("|").update(split);
  h.update_pod(kCacheCodeVersion);
  for (double v : cfg.pc_range) h.update_pod(v);
  for (const std::string& c : cfg.classes) h.update(c).update(",");
  h.update_pod(cfg.num_points);
  // The readers' camera defaults, so an empty list and the spelled-out one agree.
  const std::vector<std::string>& cams = !cfg.cameras.empty() ? cfg.cameras
                                         : nusc               ? nusc::default_cameras()
                                                              : av2::ring_cameras();
  for (const std::string& c : cams) h.update(c).update(",");
  if (nusc)
    hash_nuscenes(h, cfg, split);
  else
    hash_av2(h, cfg, split);
  key_ = h.hex();
}

bool use_prepare_cache(Dataset& ds, const DataConfig& cfg, const std::string& split) {
  const PrepareCache cache(cfg, split);
  if (cache.status() == PrepareCache::Status::kMissing) return false;
  auto gt = std::make_shared<GtByToken>();
  for (SampleGt& g : cache.read()) (*gt)[g.token] = std::move(g.gt);
  for (size_t i = 0; i < ds.size(); ++i) {
    const std::string token = ds.sample_token(i);
    DTCL_CHECK(gt->count(token), ErrorKind::kData, cache.dir(), "prepare cache lacks sample ",
               token, "; rerun `dtcl prepare CONFIG --force`");
  }
  ds.set_gt_cache(std::move(gt));
  return true;
}

PrepareCache::Status PrepareCache::status() const {
  if (!fs::exists(dir_)) return Status::kMissing;
  const std::string manifest = dir_ + "/manifest.json";
  if (!fs::exists(manifest) || !fs::exists(dir_ + "/index.json")) return Status::kPartial;
  nlohmann::json m;
  try {
    m = nlohmann::json::parse(io::read_file(manifest));
  } catch (const std::exception&) {
    return Status::kPartial;
  }
  if (!m.value("complete", false)) return Status::kPartial;
  return m.value("key", std::string()) == key_ ? Status::kReady : Status::kStale;
}

void PrepareCache::write(const std::vector<SampleGt>& gts) const {
  io::make_dirs(dir_);
  std::error_code ec;
  fs::remove(dir_ + "/manifest.json", ec);  // partial until the manifest is back
  nlohmann::json samples = nlohmann::json::array();
  for (const SampleGt& s : gts) {
    nlohmann::json inst = nlohmann::json::array();
    for (const MapInstance& m : s.gt) {
      nlohmann::json pts = nlohmann::json::array();
      for (const Point2& p : m.points) {
        pts.push_back(p.x);
        pts.push_back(p.y);
      }
      inst.push_back({{"label", m.label}, {"pts", pts}});
    }
    samples.push_back({{"token", s.token}, {"gt", inst}});
  }
  io::write_file_atomic(dir_ + "/index.json", nlohmann::json({{"samples", samples}}).dump());
  io::write_file_atomic(dir_ + "/manifest.json",
                        nlohmann::json({{"key", key_},
                                        {"samples", gts.size()},
                                        {"code_version", kCacheCodeVersion},
                                        {"complete", true}})
                            .dump(2));
}

std::vector<SampleGt> PrepareCache::read() const {
  switch (status()) {
    case Status::kMissing:
      DTCL_FAIL(ErrorKind::kData, dir_, "no prepare cache; run `dtcl prepare CONFIG`");
    case Status::kPartial:
      DTCL_FAIL(ErrorKind::kData, dir_,
                "prepare cache is partial (interrupted?); rerun `dtcl prepare CONFIG --force`");
    case Status::kStale: {
      const auto m = nlohmann::json::parse(io::read_file(dir_ + "/manifest.json"));
      DTCL_FAIL(ErrorKind::kData, dir_, "prepare cache was built for another configuration (key ",
                m.value("key", std::string()), ", expected ", key_,
                "); rerun `dtcl prepare CONFIG --force`");
    }
    case Status::kReady: break;
  }
  std::vector<SampleGt> out;
  try {
    const auto j = nlohmann::json::parse(io::read_file(dir_ + "/index.json"));
    for (const auto& s : j.at("samples")) {
      SampleGt g;
      g.token = s.at("token").get<std::string>();
      for (const auto& m : s.at("gt")) {
        MapInstance inst;
        inst.label = m.at("label").get<int>();
        const auto& pts = m.at("pts");
        for (size_t i = 0; i + 1 < pts.size(); i += 2)
          inst.points.push_back({pts[i].get<double>(), pts[i + 1].get<double>()});
        g.gt.push_back(std::move(inst));
      }
      out.push_back(std::move(g));
    }
  } catch (const nlohmann::json::exception& e) {
    DTCL_FAIL(ErrorKind::kData, dir_ + "/index.json", "corrupt prepare cache: ", e.what());
  }
  return out;
}

}  // namespace dtcl::data
