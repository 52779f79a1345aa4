#include "data/gt_export.h"

#include <atomic>
#include <exception>
#include <mutex>
#include <nlohmann/json.hpp>
#include <thread>

namespace dtcl::data {

std::vector<SampleGt> collect_gt(const Dataset& ds, int threads, Progress* progress) {
  std::vector<SampleGt> out(ds.size());
  std::atomic<size_t> next{0};
  std::exception_ptr error;
  std::mutex mu;
  auto work = [&] {
    for (;;) {
      const size_t i = next++;
      if (i >= out.size()) return;
      try {
        Sample s = ds.sample(i);
        out[i].token = s.current.token;
        out[i].gt = std::move(s.gt);
      } catch (...) {
        std::lock_guard<std::mutex> lock(mu);
        if (!error) error = std::current_exception();
        next = out.size();  // stop the other threads early
        return;
      }
      if (progress) progress->advance();
    }
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(work);
  work();
  for (std::thread& t : pool) t.join();
  if (error) std::rethrow_exception(error);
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
      const std::string cls = inst.label >= 0 && static_cast<size_t>(inst.label) < class_names.size()
                                  ? class_names[static_cast<size_t>(inst.label)]
                                  : std::string("unknown");
      vectors.push_back({{"pts", pts},
                         {"pts_num", static_cast<int64_t>(inst.points.size())},
                         {"cls_name", cls},
                         {"type", inst.label}});
    }
    all.push_back({{"sample_token", s.token}, {"vectors", vectors}});
  }
  return nlohmann::json({{"GTs", all}}).dump();
}

std::vector<int64_t> count_per_class(const std::vector<SampleGt>& gts, size_t num_classes) {
  std::vector<int64_t> n(num_classes, 0);
  for (const SampleGt& s : gts)
    for (const MapInstance& inst : s.gt)
      if (inst.label >= 0 && static_cast<size_t>(inst.label) < num_classes) ++n[static_cast<size_t>(inst.label)];
  return n;
}

}  // namespace dtcl::data
