// Checkpoints: model parameters and buffers, optimiser state, CPU RNG state
// and a JSON metadata record (iteration, epoch, resolved config and its hash,
// dataset cache hash, last evaluation, best mAP, the payload's CRC-32s),
// written atomically so that a crash mid-write never damages the previous
// checkpoint, and verified on every load (train/checkpoint_integrity.h).
//
//   CheckpointMeta meta; meta.iter = 1200; meta.config_yaml = rc.yaml; ...
//   save_checkpoint(dir + "/iter_00001200.ckpt", model, *opt, meta);
//   CheckpointMeta m = load_checkpoint(path, model, opt.get());   // restores RNG too
//
// CheckpointManager names periodic checkpoints `iter_<9 digits>.ckpt` in a
// directory, keeps the newest N, keeps `best.ckpt` by mAP and finds the
// latest intact one for `--resume auto`.
#pragma once

#include <torch/torch.h>

#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

namespace dtcl::train {

struct CheckpointMeta {
  int64_t iter = 0;   ///< optimiser steps completed
  int64_t epoch = 0;  ///< epoch the next step belongs to
  std::string config_yaml;
  std::string config_hash;
  std::string dataset_hash;
  std::string command_line;
  nlohmann::json eval;  ///< last evaluation record (null if none yet)
  double best_map = -1.0;
  nlohmann::json extra;  ///< anything else the caller keeps (trainer state)
  /// CRC-32 per saved tensor and over all (payload_record); set by
  /// save_checkpoint, null in checkpoints written before it existed.
  nlohmann::json payload;

  nlohmann::json to_json() const;
  static CheckpointMeta from_json(const nlohmann::json& j);
};

/// Writes model, optimiser (may be null), the CPU RNG state and `meta` (with
/// its payload record) to `path` atomically, and reads the written file back
/// through its zip CRC-32s before it replaces `path`. Throws
/// dtcl::Error(kIo, path) if the file cannot be written (unwritable
/// directory, full disk); the previous file survives.
void save_checkpoint(const std::string& path, torch::nn::Module& model,
                     torch::optim::Optimizer* opt, const CheckpointMeta& meta);

/// Loads `path` into `model` (and `opt` if non-null), restores the CPU RNG
/// state and returns the metadata. Throws dtcl::Error(kIo, path) when the
/// file is missing or unreadable, and dtcl::Error(kData, path) when its
/// parameters do not match the model or it is damaged ("damaged checkpoint:
/// entry 'archive/data/3' (tensor 'fc.weight'): CRC-32 ..."): every zip
/// entry's CRC-32 and every tensor's payload CRC-32 is checked before the
/// model is touched.
CheckpointMeta load_checkpoint(const std::string& path, torch::nn::Module& model,
                               torch::optim::Optimizer* opt, bool restore_rng = true);

/// Loads only the model parameters and buffers of a checkpoint (no
/// optimiser, RNG untouched) and returns its metadata; strict as
/// load_checkpoint.
CheckpointMeta load_model_weights(const std::string& path, torch::nn::Module& model);

/// What a non-strict weight load did: the keys it copied, the model's keys
/// the checkpoint lacks, the checkpoint's keys the model lacks, and keys
/// whose shapes differ (not copied).
struct PartialLoad {
  int64_t copied = 0;
  std::vector<std::string> missing, unexpected, mismatched;
};

/// Copies every checkpoint tensor whose name and shape match a parameter or
/// buffer of `model` (mmdet's load_checkpoint(strict=False)); the integrity
/// checks are those of load_checkpoint. Nothing else is touched.
PartialLoad load_weights_partial(const std::string& path, torch::nn::Module& model);

/// Reads only the metadata of a checkpoint (after the zip CRC-32 check).
CheckpointMeta read_checkpoint_meta(const std::string& path);

class CheckpointManager {
 public:
  /// `dir` is created if absent; `keep_last` 0 keeps every checkpoint.
  CheckpointManager(std::string dir, int keep_last);

  /// Saves `iter_<meta.iter>.ckpt`, then removes the oldest periodic
  /// checkpoints beyond keep_last. Returns the path written.
  std::string save(torch::nn::Module& model, torch::optim::Optimizer* opt,
                   const CheckpointMeta& meta);
  /// Saves `best.ckpt`.
  std::string save_best(torch::nn::Module& model, torch::optim::Optimizer* opt,
                        const CheckpointMeta& meta);
  /// Periodic checkpoints, oldest first (by iteration in the name).
  std::vector<std::string> list() const;
  /// The newest periodic checkpoint, if any.
  std::optional<std::string> latest() const;
  /// The newest periodic checkpoint whose zip entries pass their CRC-32
  /// check; each newer damaged one is skipped with a warning naming it and
  /// its damage (when `warn`). None when there are no checkpoints; throws
  /// dtcl::Error(kData, dir) when every one is damaged.
  std::optional<std::string> latest_intact(bool warn = true) const;
  const std::string& dir() const { return dir_; }

 private:
  std::string dir_;
  int keep_last_;
};

}  // namespace dtcl::train
