#include "predict/consistency.h"

#include "eval/consistency/cmap_input.h"

namespace dtcl::predict {

std::vector<eval::CmapSample> cmap_samples(const SplitPredictions& p) {
  std::vector<eval::CmapSample> out(p.tokens.size());
  for (size_t i = 0; i < out.size(); ++i) {
    out[i].token = p.tokens[i];
    out[i].frame = p.frames.at(i);
    out[i].gts = p.gts[i];
    out[i].preds = p.preds[i];
  }
  return out;
}

ConsistencyScore evaluate_consistency(const SplitPredictions& p, const data::DataConfig& data,
                                      eval::CmapOptions options) {
  std::vector<eval::CmapSample> samples = cmap_samples(p);
  const std::vector<double>& pc = data.pc_range;
  options.class_names = data.classes;
  options.grid = eval::cmap_layout({pc[0], pc[1], pc[2], pc[3]}, samples);
  options.validate();
  ConsistencyScore s;
  s.result = eval::evaluate_cmap(samples, options);
  s.options = std::move(options);
  return s;
}

}  // namespace dtcl::predict
