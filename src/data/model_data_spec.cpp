#include "data/model_data_spec.h"

#include "data/camera_count.h"
#include "data/data_config.h"

namespace dtcl::data {

ModelDataSpec model_data_spec(const DataConfig& data) {
  ModelDataSpec s;
  s.pc_range = data.pc_range;
  s.num_classes = static_cast<int64_t>(data.classes.size());
  s.bev_h = data.bev_h;
  s.bev_w = data.bev_w;
  s.num_cams = num_cameras(data);
  return s;
}

}  // namespace dtcl::data
