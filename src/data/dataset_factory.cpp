#include "data/dataset_factory.h"

#include "core/error.h"
#include "data/av2/av2_dataset.h"
#include "data/nuscenes/nuscenes_dataset.h"
#include "data/prepare_cache.h"

namespace dtcl::data {

namespace {

std::unique_ptr<Dataset> make_reader(const DataConfig& cfg, const std::string& split) {
  switch (cfg.dataset) {
    case DatasetKind::kNuScenes: return std::make_unique<nusc::NuScenesDataset>(cfg, split);
    case DatasetKind::kArgoverse2: return std::make_unique<av2::Av2Dataset>(cfg, split);
  }
  DTCL_FAIL(ErrorKind::kConfig, "data.dataset", "unknown dataset kind");
}

}  // namespace

std::unique_ptr<Dataset> make_dataset(const DataConfig& cfg, const std::string& split,
                                      bool use_cache) {
  std::unique_ptr<Dataset> ds = make_reader(cfg, split);
  if (use_cache) use_prepare_cache(*ds, cfg, split);
  return ds;
}

}  // namespace dtcl::data
