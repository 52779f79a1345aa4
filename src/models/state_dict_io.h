// Loading PyTorch `state_dict` files (`torch.save(model.state_dict(), f)`,
// the zip pickle format of PyTorch ≥ 1.6) into a libtorch module, matching
// parameter and buffer names key for key.
//
//   auto report = load_state_dict_file(*resnet, "resnet50-19c8e357.pth", {"fc."});
#pragma once

#include <torch/torch.h>

#include <map>
#include <string>
#include <vector>

namespace dtcl::models {

/// Reads a `.pth` state dict: name → tensor (CPU). Throws dtcl::Error(kIo) if
/// the file cannot be read, dtcl::Error(kData) if it is not a dict of tensors
/// or a zip entry fails its CRC-32 check ("damaged file: entry
/// 'resnet/data/3' (tensor 'conv1.weight'): CRC-32 ...").
std::map<std::string, torch::Tensor> read_state_dict(const std::string& path);

struct LoadReport {
  int loaded = 0;                    ///< tensors copied
  std::vector<std::string> skipped;  ///< file keys dropped by ignore_prefixes
};

/// Copies every tensor of `path` into the same-named parameter or buffer of
/// `module` (on its device and dtype). Keys starting with one of
/// `ignore_prefixes` are skipped. A module tensor missing from the file, a
/// file key with no module tensor, or a shape mismatch throws
/// dtcl::Error(kData, path, ...) naming the key.
LoadReport load_state_dict_file(torch::nn::Module& module, const std::string& path,
                                const std::vector<std::string>& ignore_prefixes = {});

}  // namespace dtcl::models
