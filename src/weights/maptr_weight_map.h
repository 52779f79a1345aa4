// The parameter-name tables of `dtcl convert-weights`: how every tensor of a
// MapTR / MapTRv2 mmdet3d checkpoint lands in our module tree
// (models/dtcl_mapper.h). One table per source format, in
// maptr_weight_map.cpp, written to be read as documentation.
//
// A rule's source pattern is a MapTR state-dict name in which `{n}` matches a
// decimal index (a layer, a branch) and `{*}` matches the rest of the name
// (one or more characters); the target pattern uses the same placeholders in
// the same order. The first matching rule wins.
//
//   for (const WeightRule& r : weight_rules(SourceFormat::kMapTR)) ...
//   auto target = match_weight_rule(r, "pts_bbox_head.cls_branches.3.6.bias");
//   // → "decoder.cls_branches.3.seq.6.bias"
#pragma once

#include <optional>
#include <string>
#include <vector>

namespace dtcl::weights {

enum class SourceFormat { kMapTR, kMapTRv2 };

/// "maptr" | "maptrv2"; throws dtcl::Error(kUsage, "--from") otherwise.
SourceFormat parse_source_format(const std::string& name);
const char* source_format_name(SourceFormat f);

/// How a source tensor becomes the target tensor.
enum class WeightTransform {
  kCopy,              ///< same layout
  kLeadingRows,       ///< the first target.size(0) rows (MapTR allocates 4 level embeddings)
  kGktTapOrder,       ///< GKT attention-weight rows: MapTR's tap order x-major → ours y-major
  kLssCameraColumns,  ///< DepthNet camera-vector entries: MapTRv2's order → ours
  kConvBiasIntoBn,    ///< a conv bias before a BatchNorm (ours has none): subtracted
                      ///< from the target BN's running_mean, after it is copied
  kDrop,              ///< no target: training-only or unused at inference (the note says why)
  kCopyIfBuilt,       ///< a training-only module's tensor: copied (as kCopy) when the
                      ///< config builds its target, dropped when it does not
};

struct WeightRule {
  const char* source;  ///< MapTR name pattern
  const char* target;  ///< our name pattern ("" for kDrop)
  WeightTransform transform;
  const char* note;  ///< why the rule is as it is (MapTR source file)
};

/// The rules of one source format, in matching order.
const std::vector<WeightRule>& weight_rules(SourceFormat f);

/// The target name of `source_key` under `rule` ("" for a kDrop rule), or
/// nullopt when the rule does not match.
std::optional<std::string> match_weight_rule(const WeightRule& rule, const std::string& source_key);

/// The source name that `rule` maps onto `target_key` (the inverse of
/// match_weight_rule), or nullopt. Used to name the MapTR key an unfilled
/// target expects.
std::optional<std::string> invert_weight_rule(const WeightRule& rule,
                                              const std::string& target_key);

}  // namespace dtcl::weights
