#include "predict/raw_outputs.h"

#include "core/error.h"
#include "core/geometry/range_tensor.h"
#include "core/io/atomic_file.h"
#include "writers/npy_writer.h"

namespace dtcl::predict {
namespace {

/// Normalised points [.., 2] → metres over pc_range.
torch::Tensor to_metres(const torch::Tensor& pts, const std::vector<double>& pc) {
  return denormalize_points(pts, Range2d::from_pc_range(pc));
}

nlohmann::json nested(const torch::Tensor& t) {
  const auto c = t.to(torch::kCPU, torch::kDouble).contiguous();
  if (c.dim() == 0) return c.item<double>();
  nlohmann::json a = nlohmann::json::array();
  for (int64_t i = 0; i < c.size(0); ++i) a.push_back(nested(c[i]));
  return a;
}

std::vector<int64_t> shape_of(const torch::Tensor& t) { return t.sizes().vec(); }

}  // namespace

nlohmann::json raw_predictions_json(const models::MapPredictions& pred,
                                    const std::vector<double>& pc_range, int64_t b) {
  TORCH_CHECK(pred.cls_logits.dim() == 4 && pred.points.dim() == 5 && pc_range.size() == 4,
              "raw_predictions_json: expected cls_logits [L, B, Q, C], points [L, B, Q, P, 2]");
  const int64_t L = pred.cls_logits.size(0);
  const auto scores = torch::sigmoid(pred.cls_logits[L - 1][b].detach().to(torch::kDouble));
  const auto pts = to_metres(pred.points[L - 1][b].detach().to(torch::kDouble), pc_range);
  return {
      {"layer", L - 1}, {"pc_range", pc_range}, {"scores", nested(scores)}, {"pts", nested(pts)}};
}

void write_raw_detail(const std::string& dir, models::DTCLMapper& model,
                      const data::FrameBatch& frame, const models::MapPredictions& pred,
                      const std::vector<double>& pc_range) {
  io::make_dirs(dir);
  nlohmann::json index = nlohmann::json::object();
  auto put = [&](const std::string& name, const torch::Tensor& t, const std::string& what) {
    const auto f = t.detach().to(torch::kCPU, torch::kFloat).contiguous();
    writers::write_npy(dir + "/" + name + ".npy", f);
    index[name] = {{"shape", shape_of(f)}, {"what", what}};
  };
  {
    torch::NoGradGuard ng;
    const auto images = frame.images.narrow(0, 0, 1).flatten(0, 1);  // [N, 3, H, W]
    const auto feats = model->neck->forward(model->backbone->forward(images));
    for (size_t l = 0; l < feats.size(); ++l) {
      put("neck_" + std::to_string(l), feats[l],
          "FPN output level " + std::to_string(l) + " per camera (img_neck output), [N, C, h, w]");
    }
  }
  const auto bev = pred.bev[0];  // [C, H, W]
  put("bev", bev, "BEV features [C, bev_h, bev_w], row 0 = ymin (model frame)");
  put("bev_tokens", bev.flatten(1).transpose(0, 1),
      "BEV features [bev_h*bev_w, C] row-major, the order of MapTR's bev_embed");
  for (int64_t l = 0; l < pred.cls_logits.size(0); ++l) {
    const std::string p = "dec_" + std::to_string(l);
    put(p + "_scores", torch::sigmoid(pred.cls_logits[l][0]),
        "decoder layer " + std::to_string(l) + " sigmoid scores [Q, C]");
    put(p + "_pts", to_metres(pred.points[l][0], pc_range),
        "decoder layer " + std::to_string(l) + " points [Q, P, 2] metres (x, y)");
  }
  io::write_file_atomic(dir + "/index.json", index.dump(2) + "\n");
}

}  // namespace dtcl::predict
