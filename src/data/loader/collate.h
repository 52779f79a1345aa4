// Collation: a list of Dataset samples → one data::Batch of tensors
// (data/batch.h documents every field's dtype, shape and frame). What is
// produced (data config switches; all off = images + matrices + vector GT):
//   current frame: images, model2img, intrinsics, cam2model, img_aug, the
//     original intrinsics, cam2ego, model2ego, can_bus, tokens;
//     targets.labels / points (every equivalent ordering, padded to
//     data.max_orderings); rasters (semantic + instance masks) when
//     data.rasters; depth when data.depth; MapTRv2's
//     BEV / perspective segmentation masks when data.aux_seg.bev / .pv.
//   history[k] (the first data.history_frames of each sample's history): the
//     same sensor tensors and vector GT (no rasters, no depth);
//     history2current (SE(3), 4×4) and its SE(2) part (3×3).
// Threads: images and LiDAR sweeps are decoded on data.num_workers threads
// (one job per sample sweep and per (sample, camera) image).
// Determinism: the photometric augmentation and the subsampling of
// > max_orderings shifts are seeded by (seed, epoch, sample index; the
// augmentation also by camera), so a batch is the same whoever builds it,
// whenever, on any number of threads.
//
//   Batch b = collate(samples, ids, cfg.data, /*training=*/true, epoch_seed(cfg.seed, epoch));
#pragma once

#include <cstdint>
#include <vector>

#include "data/batch.h"
#include "data/data_config.h"
#include "data/sample.h"

namespace dtcl::data {

/// The seed of an epoch's per-sample randomness: `seed` and `epoch` mixed
/// (splitmix64), the `epoch_seed` argument of collate().
uint64_t epoch_seed(uint64_t seed, int64_t epoch);

/// Collates samples into a Batch (synchronously). `sample_ids` seed the
/// per-sample randomness (see the banner); `epoch_seed` mixes seed and epoch.
/// Of each sample's history frames the first cfg.history_frames are batched;
/// the can_bus deltas use the sample's previous frame either way.
Batch collate(const std::vector<Sample>& samples, const std::vector<size_t>& sample_ids,
              const DataConfig& cfg, bool training, uint64_t epoch_seed);

}  // namespace dtcl::data
