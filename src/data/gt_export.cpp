#include "data/gt_export.h"

#include <nlohmann/json.hpp>

#include "core/parallel_for.h"

namespace dtcl::data {

std::vector<SampleGt> collect_gt(const Dataset& ds, int threads, Progress* progress) {
  std::vector<SampleGt> out(ds.size());
  parallel_for(out.size(), threads, [&](size_t i) {
    Sample s = ds.sample(i);
    out[i].token = s.current.token;
    out[i].gt = std::move(s.gt);
    out[i].scene = s.current.scene;
    out[i].model2global = s.current.ego2global * s.current.model2ego;
    if (progress) progress->advance();
  });
  return out;
}

std::string gt_annotations_json(const std::vector<SampleGt>& gts,
                                const std::vector<std::string>& class_names) {
  nlohmann::json all = nlohmann::json::array();
  for (const SampleGt& s : gts) {
    nlohmann::json vectors = nlohmann::json::array();
    for (const MapInstance& inst : s.gt) {
      nlohmann::json pts = nlohmann::json::array();
      for (const Point2& p : inst.points) pts.push_back({p.x, p.y});
      const std::string cls =
          inst.label >= 0 && static_cast<size_t>(inst.label) < class_names.size()
              ? class_names[static_cast<size_t>(inst.label)]
              : std::string("unknown");
      vectors.push_back({{"pts", pts},
                         {"pts_num", static_cast<int64_t>(inst.points.size())},
                         {"cls_name", cls},
                         {"type", inst.label}});
    }
    const Eigen::Matrix3d r = s.model2global.rotation.toRotationMatrix();
    nlohmann::json rot = nlohmann::json::array();
    for (int i = 0; i < 3; ++i) rot.push_back({r(i, 0), r(i, 1), r(i, 2)});
    const Eigen::Vector3d& t = s.model2global.translation;
    all.push_back({{"sample_token", s.token},
                   {"scene_token", s.scene},
                   {"model2global", {{"rotation", rot}, {"translation", {t.x(), t.y(), t.z()}}}},
                   {"vectors", vectors}});
  }
  return nlohmann::json({{"GTs", all}}).dump();
}

std::vector<int64_t> count_per_class(const std::vector<SampleGt>& gts, size_t num_classes) {
  std::vector<int64_t> n(num_classes, 0);
  for (const SampleGt& s : gts)
    for (const MapInstance& inst : s.gt)
      if (inst.label >= 0 && static_cast<size_t>(inst.label) < num_classes)
        ++n[static_cast<size_t>(inst.label)];
  return n;
}

}  // namespace dtcl::data
