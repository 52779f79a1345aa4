#include "weights/weight_convert.h"

#include <set>
#include <sstream>

#include "core/error.h"

namespace dtcl::weights {
namespace {

std::string shape_of(const torch::Tensor& t) {
  std::ostringstream s;
  s << t.sizes();
  return s.str();
}

// Ours (models/lss.h lss_camera_vector): fx fy cx cy a00 a01 a10 a11 t0 t1
// cam[3x4]; MapTRv2 get_mlp_input: fx fy cx cy a00 a01 t0 a10 a11 t1 cam[3x4].
// Entry i of ours is entry kLssFrom[i] of theirs.
const int64_t kLssFrom[22] = {0,  1,  2,  3,  4,  5,  7,  8,  6,  9,  10,
                              11, 12, 13, 14, 15, 16, 17, 18, 19, 20, 21};

torch::Tensor lss_index() {
  return torch::from_blob(const_cast<int64_t*>(kLssFrom), {22}, torch::kLong);
}

/// The source tensor in the target's layout, or undefined when the layouts
/// cannot agree (reported as a shape mismatch by the caller).
torch::Tensor transform(const WeightRule& rule, const torch::Tensor& src, const torch::Tensor& dst,
                        const models::ModelConfig& m) {
  switch (rule.transform) {
    case WeightTransform::kCopy:
    case WeightTransform::kCopyIfBuilt: return src;
    case WeightTransform::kLeadingRows:
      if (src.dim() != dst.dim() || src.dim() == 0 || src.size(0) < dst.size(0)) return {};
      return src.narrow(0, 0, dst.size(0));
    case WeightTransform::kGktTapOrder: {
      // Rows are (head, level, tap). MapTR builds its tap offsets with
      // torch.meshgrid(x, y) → tap = kx·kh + ky; ops::gkt_sample reads tap
      // ky·kw + kx. View the taps as [kw][kh] and transpose to [kh][kw].
      const int64_t kh = m.view_transformer.gkt.kernel[0], kw = m.view_transformer.gkt.kernel[1];
      if (src.dim() == 0 || src.size(0) % (kh * kw) != 0) return {};
      std::vector<int64_t> v{src.size(0) / (kh * kw), kw, kh};
      for (int64_t d = 1; d < src.dim(); ++d) v.push_back(src.size(d));
      return src.reshape(v).transpose(1, 2).reshape(src.sizes());
    }
    case WeightTransform::kLssCameraColumns: {
      if (src.dim() == 1 && src.size(0) == 22) return src.index_select(0, lss_index());
      if (src.dim() == 2 && src.size(1) == 22) return src.index_select(1, lss_index());
      return {};
    }
    case WeightTransform::kConvBiasIntoBn: return src;
    case WeightTransform::kDrop: break;
  }
  return {};
}

bool any_glob(const std::vector<std::string>& patterns, const std::string& a,
              const std::string& b = std::string()) {
  for (const auto& p : patterns) {
    if (glob_match(p, a) || (!b.empty() && glob_match(p, b))) return true;
  }
  return false;
}

}  // namespace

bool glob_match(const std::string& pattern, const std::string& text) {
  // Iterative wildcard match with back-tracking to the last '*'.
  size_t p = 0, t = 0, star = std::string::npos, mark = 0;
  while (t < text.size()) {
    if (p < pattern.size() && pattern[p] == '*') {
      star = p++;
      mark = t;
    } else if (p < pattern.size() && pattern[p] == text[t]) {
      ++p;
      ++t;
    } else if (star != std::string::npos) {
      p = star + 1;
      t = ++mark;
    } else {
      return false;
    }
  }
  while (p < pattern.size() && pattern[p] == '*') ++p;
  return p == pattern.size();
}

namespace {

/// The first rule matching source `key`, with its target in `*target`; null
/// if none matches.
const WeightRule* find_rule(const std::vector<WeightRule>& rules, const std::string& key,
                            std::string* target) {
  for (const auto& candidate : rules) {
    if (auto t = match_weight_rule(candidate, key)) {
      *target = *t;
      return &candidate;
    }
  }
  return nullptr;
}

/// The source key whose rule produces `target` ("" if no rule does).
std::string expected_source_key(const std::vector<WeightRule>& rules, const std::string& target) {
  for (const auto& rule : rules) {
    if (auto s = invert_weight_rule(rule, target)) return *s;
  }
  return "";
}

/// Throws one error listing every problem of the report, if any.
void fail_on_problems(const ConvertReport& r, SourceFormat format, const std::string& source_name) {
  if (r.problems.empty()) return;
  std::string msg = std::to_string(r.problems.size()) + " problem(s) converting with the " +
                    source_format_name(format) + " table:";
  for (const auto& p : r.problems) msg += "\n  " + p;
  msg += "\n(--allow-missing PATTERN accepts the keys it matches; see docs/models.md)";
  DTCL_FAIL(ErrorKind::kData, source_name, msg);
}

}  // namespace

ConvertReport convert_weights(const std::map<std::string, torch::Tensor>& source,
                              SourceFormat format, const models::ModelConfig& model_cfg,
                              torch::nn::Module& model,
                              const std::vector<std::string>& allow_missing,
                              const std::string& source_name) {
  const auto& rules = weight_rules(format);
  std::map<std::string, torch::Tensor> targets;
  for (const auto& p : model.named_parameters(true)) targets.emplace(p.key(), p.value());
  for (const auto& b : model.named_buffers(true)) targets.emplace(b.key(), b.value());
  std::map<std::string, std::string> filled_by;              // target → source key
  std::vector<std::pair<std::string, torch::Tensor>> folds;  // kConvBiasIntoBn
  std::set<std::string> mismatched;  // targets whose source is already reported
  ConvertReport r;
  auto problem = [&](bool waived, std::string line) {
    (waived ? r.waived : r.problems).push_back(std::move(line));
  };
  torch::NoGradGuard no_grad;
  for (const auto& [key, src] : source) {
    std::string target;
    const WeightRule* rule = find_rule(rules, key, &target);
    const bool waived = any_glob(allow_missing, key);
    if (rule == nullptr) {
      problem(waived, "unmapped source key " + key + " " + shape_of(src) + ": no rule of the " +
                          source_format_name(format) + " table matches it");
      continue;
    }
    if (rule->transform == WeightTransform::kDrop) {
      r.dropped.push_back(key);
      continue;
    }
    auto it = targets.find(target);
    if (it == targets.end() && rule->transform == WeightTransform::kCopyIfBuilt) {
      r.dropped.push_back(key);  // a training-only module this config does not build
      continue;
    }
    if (it == targets.end()) {
      problem(waived, "unmapped source key " + key + " " + shape_of(src) + ": its target " +
                          target + " is not in the model this config builds");
      continue;
    }
    if (auto prev = filled_by.find(target); prev != filled_by.end()) {
      problem(waived, "source keys " + prev->second + " and " + key + " both map to " + target);
      continue;
    }
    auto& dst = it->second;
    if (rule->transform == WeightTransform::kConvBiasIntoBn) {
      if (src.sizes() != dst.sizes()) {
        problem(waived, "shape mismatch: source " + key + " " + shape_of(src) + " -> target " +
                            target + " " + shape_of(dst));
      } else {
        folds.emplace_back(target, src);
      }
      continue;
    }
    torch::Tensor value = transform(*rule, src, dst, model_cfg);
    if (!value.defined() || value.sizes() != dst.sizes()) {
      problem(waived, "shape mismatch: source " + key + " " + shape_of(src) + " -> target " +
                          target + " " + shape_of(dst));
      mismatched.insert(target);
      continue;
    }
    dst.copy_(value.to(dst.device(), dst.scalar_type()));
    filled_by.emplace(target, key);
    ++r.copied;
  }
  // BN(conv(x) + b) with running mean μ is BN(conv(x)) with mean μ − b.
  for (const auto& [target, bias] : folds) {
    targets.at(target).sub_(bias.to(targets.at(target).scalar_type()));
  }
  for (const auto& [name, t] : targets) {
    if (filled_by.count(name) || mismatched.count(name)) continue;
    const std::string expected = expected_source_key(rules, name);
    const std::string from = expected.empty() ? std::string(" (no rule produces it)")
                                              : " (expected source key " + expected + ")";
    problem(any_glob(allow_missing, name, expected),
            "unfilled target " + name + " " + shape_of(t) + from);
  }
  fail_on_problems(r, format, source_name);
  return r;
}

torch::Tensor to_source_layout(const WeightRule& rule, const torch::Tensor& ours,
                               const models::ModelConfig& m) {
  switch (rule.transform) {
    case WeightTransform::kCopy:
    case WeightTransform::kCopyIfBuilt: return ours;
    case WeightTransform::kLeadingRows: {
      if (ours.dim() == 0 || ours.size(0) >= kMapTRLevelEmbedRows) return ours;
      std::vector<int64_t> pad(ours.sizes().begin(), ours.sizes().end());
      pad[0] = kMapTRLevelEmbedRows - ours.size(0);
      return torch::cat({ours, torch::zeros(pad, ours.options())});
    }
    case WeightTransform::kGktTapOrder: {
      // Ours (head, level, ky, kx) back to MapTR's (head, level, kx, ky).
      const int64_t kh = m.view_transformer.gkt.kernel[0], kw = m.view_transformer.gkt.kernel[1];
      std::vector<int64_t> v{ours.size(0) / (kh * kw), kh, kw};
      for (int64_t d = 1; d < ours.dim(); ++d) v.push_back(ours.size(d));
      return ours.reshape(v).transpose(1, 2).reshape(ours.sizes());
    }
    case WeightTransform::kLssCameraColumns: {
      const int64_t dim = ours.dim() == 1 ? 0 : 1;
      return torch::zeros_like(ours).index_copy_(dim, lss_index(), ours);
    }
    case WeightTransform::kConvBiasIntoBn: return torch::zeros_like(ours);
    case WeightTransform::kDrop: break;
  }
  DTCL_FAIL(ErrorKind::kRuntime, rule.source, "a dropped source tensor has no layout of ours");
}

}  // namespace dtcl::weights
