// Proof that a checkpoint loads the bytes that were saved, at two levels:
//  - the zip archive: each entry's stored CRC-32 (io::check_zip), which
//    names the damaged entry and, by matching the damaged bytes against the
//    loaded tensors, the tensor it held;
//  - the payload record in the checkpoint's JSON metadata: a CRC-32 per
//    saved tensor (model parameters and buffers, AdamW state, RNG state)
//    and one over all of them, compared after deserialisation.
//
//   meta.extra["payload"] = payload_record(tensors);                 // on save
//   PayloadVerifier v(meta.payload, path); v.check(loaded); v.finish();   // on load
//   if (auto d = checkpoint_damage(path)) log::warn(*d);              // --resume auto
#pragma once

#include <torch/torch.h>

#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace dtcl::train {

using NamedTensors = std::vector<std::pair<std::string, torch::Tensor>>;

/// CRC-32 of a tensor's values (row-major, as a contiguous CPU copy).
uint32_t tensor_crc32(const torch::Tensor& t);

/// {"algorithm": "crc32", "crc32": "<hex over every tensor, by name>",
///  "tensors": {"<name>": "<hex>", ...}}. Names must be unique.
nlohmann::json payload_record(const NamedTensors& tensors);

/// Compares loaded tensors with a payload record, part by part (model
/// tensors before they are copied, optimiser state after it is loaded).
/// A null record (checkpoints older than the record) passes.
class PayloadVerifier {
 public:
  PayloadVerifier(nlohmann::json record, std::string path);
  /// Each tensor's CRC-32 against the record. Throws dtcl::Error(kData,
  /// path) naming the first differing tensor, or one the record lacks.
  void check(const NamedTensors& tensors);
  /// Once every recorded tensor was checked: the CRC-32 over all of them
  /// against the record's (a no-op after a partial load, e.g. without the
  /// optimiser).
  void finish() const;

 private:
  nlohmann::json record_;
  std::string path_;
  std::map<std::string, std::pair<uint32_t, uint64_t>> seen_;  // crc, bytes
};

/// PayloadVerifier's check() then finish() on one set of tensors.
void verify_payload(const nlohmann::json& record, const NamedTensors& tensors,
                    const std::string& path);

/// The AdamW state of `opt` as named tensors "optimizer:<param>.exp_avg",
/// ".exp_avg_sq", ".max_exp_avg_sq", ".step", the parameter named as in
/// `model`. Parameters without state (no step yet) are left out.
NamedTensors adamw_state_tensors(torch::optim::Optimizer& opt, torch::nn::Module& model);

/// Model parameters ("<name>") and buffers ("buffer:<name>"), as
/// checkpoints store them.
NamedTensors model_tensors(torch::nn::Module& model);

/// "" if every zip entry of `path` matches its CRC-32, else a message
/// naming each damaged entry and, where `loaded` holds the damaged bytes,
/// the tensor: "entry 'archive/data/3' (tensor 'fc.weight'): CRC-32 ...".
std::string describe_zip_damage(const std::string& path, const NamedTensors& loaded);

/// Throws dtcl::Error(kData, path, "damaged checkpoint: ...") if any zip
/// entry of `path` fails its CRC-32; `loaded` names tensors as above.
void require_intact_zip(const std::string& path, const NamedTensors& loaded);

/// The zip-level damage of checkpoint `path` ("" if intact, or a one-line
/// reason, also for a missing or unreadable file), without deserialising
/// it: what `--resume auto` checks before choosing a checkpoint.
std::string checkpoint_damage(const std::string& path);

}  // namespace dtcl::train
