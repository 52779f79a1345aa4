#include "data/dataset.h"

#include "core/error.h"
#include "data/nuscenes/nuscenes_dataset.h"

namespace dtcl::data {

std::unique_ptr<Dataset> make_dataset(const DataConfig& cfg, const std::string& split) {
  switch (cfg.dataset) {
    case DatasetKind::kNuScenes:
      return std::make_unique<nusc::NuScenesDataset>(cfg, split);
    case DatasetKind::kArgoverse2:
      break;
  }
  DTCL_FAIL(ErrorKind::kConfig, "data.dataset",
            "this build has no Argoverse 2 reader yet (src/data/av2/av2_dataset.h)");
}

}  // namespace dtcl::data
