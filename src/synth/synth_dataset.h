// `dtcl synth`: generates the synthetic driving world as a complete
// nuScenes dataset (v1.0-mini tables, map expansion 1.3, key-frame JPEGs
// and LIDAR_TOP .pcd.bin at 2 Hz), a splits file and a ready config.
//
//   SynthOptions o;
//   o.out = "/tmp/synth";  o.scenes = 16;  o.seed = 0;  o.size = SizePreset::kTiny;
//   SynthStats st = generate_dataset(o);
//   // st.images_per_second, st.seconds; /tmp/synth/config.yaml is ready
//
// Layout written under o.out:
//   v1.0-mini/*.json (13 tables)    maps/expansion/synth-town.json (--towns N:
//     synth-town-1.json ... synth-town-N.json)
//   maps/<token>.png (semantic prior raster of each town, referenced by map.json)
//   samples/CAM_*/<log>__CAM_*__<ts>.jpg   samples/LIDAR_TOP/<log>__LIDAR_TOP__<ts>.pcd.bin
//   splits.json ({"train": [...], "val": [...], "mini_train", "mini_val"}; with
//     towns >= 2 also "geographic": {"train": [...], "val": [...]}, whole towns in val)
//   config.yaml (_base_ = <base_config>, data.root = o.out)
// Output is identical for a seed whatever `threads` is.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "synth/synth_options.h"

namespace dtcl::synth {

/// Generates the dataset in `options.format` (AV2: see av2_output.h).
/// Throws dtcl::Error(kUsage) for bad options and dtcl::Error(kIo) when a
/// file cannot be written.
SynthStats generate_dataset(const SynthOptions& options);

}  // namespace dtcl::synth
