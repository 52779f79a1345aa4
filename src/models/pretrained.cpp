#include "models/pretrained.h"

#include <cstdlib>
#include <filesystem>

#include "core/error.h"
#include "models/state_dict_io.h"

namespace dtcl::models {

std::string resolve_pretrained_path(const std::string& configured) {
  if (configured.empty() || configured == "none") return "";
  const std::string prefix = "weights/";
  const char* dir = std::getenv("DTCL_WEIGHTS");
  if (dir != nullptr && *dir != '\0' && configured.rfind(prefix, 0) == 0) {
    return (std::filesystem::path(dir) / configured.substr(prefix.size())).string();
  }
  return configured;
}

void require_pretrained_file(const std::string& configured) {
  const std::string path = resolve_pretrained_path(configured);
  if (path.empty()) return;
  DTCL_CHECK(std::filesystem::is_regular_file(path), ErrorKind::kConfig,
             "model.backbone.pretrained", "ImageNet weights '", path,
             "' not found. Put torchvision's file of that name "
             "(ResNet-50 IMAGENET1K_V1: resnet50-0676ba61.pth; docs/models.md says how to get it) "
             "into weights/ of the checkout or into $DTCL_WEIGHTS, or pass "
             "--set model.backbone.pretrained=none to train the backbone from scratch on purpose");
}

void load_pretrained_backbone(ResNetImpl& backbone, const std::string& configured) {
  const std::string path = resolve_pretrained_path(configured);
  if (path.empty()) return;
  require_pretrained_file(configured);
  // torchvision's classifier, and the stages a truncated backbone does not build.
  std::vector<std::string> skip{"fc."};
  for (int k = backbone.options().num_stages(); k < 4; ++k)
    skip.push_back("layer" + std::to_string(k + 1) + ".");
  load_state_dict_file(backbone, path, skip);
}

}  // namespace dtcl::models
