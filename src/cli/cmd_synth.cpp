
#include <cstdio>
#include <filesystem>
#include <iostream>

#include "cli/args.h"
#include "cli/commands.h"
#include "cli/repository_root.h"
#include "core/error.h"
#include "synth/synth_dataset.h"

namespace dtcl::cli {
namespace {

namespace fs = std::filesystem;

}  // namespace

int run_synth(const Args& args) {
  ArgParser p("synth",
              "Generate the synthetic driving world as a nuScenes dataset or Argoverse 2 logs.");
  p.option("--out", "DIR", "output dataset root");
  p.option("--format", "nuscenes|av2", "dataset layout to write", "nuscenes");
  p.option("--scenes", "N", "number of scenes", "8");
  p.option("--frames", "N", "key frames per scene (2 Hz); av2: lidar sweeps per log (10 Hz)", "10");
  p.option("--seed", "S", "random seed", "0");
  p.option("--size", "tiny|small|full",
           "image size: 384x216, 800x450 or 1600x900 (av2: 384x291, 1024x775 or 2048x1550)",
           "tiny");
  p.option("--base-config", "FILE",
           "config that DIR/config.yaml inherits (default <repo>/configs/dtcl_tiny_synth.yaml)",
           "");
  p.option("--towns", "N",
           "towns (separate road networks and map locations); N >= 2 also writes "
           "the geographic split, whole towns in val (data.split_scheme: geographic)",
           "1");
  p.option("--threads", "N", "render threads (0 = all cores)", "0");
  p.flag("--preview", "also write DIR/preview.png, a contact sheet of one frame");
  p.flag("--quiet", "print warnings and errors only (CI)");
  if (!p.parse(args)) return 0;

  synth::SynthOptions o;
  o.out = p.get("--out");
  DTCL_CHECK(!o.out.empty(), ErrorKind::kUsage, "--out", "an output directory is required");
  o.format = synth::parse_format(p.get("--format"));
  o.scenes = p.get_int("--scenes");
  o.frames = p.get_int("--frames");
  const int seed = p.get_int("--seed");
  DTCL_CHECK(seed >= 0, ErrorKind::kUsage, "--seed", "must be >= 0, got ", seed);
  o.seed = static_cast<uint64_t>(seed);
  o.size = synth::parse_size(p.get("--size"));
  o.threads = p.get_int("--threads");
  o.towns = p.get_int("--towns");
  o.preview = p.has("--preview");
  o.base_config = p.get("--base-config");
  if (o.base_config.empty()) {
    const std::string repo = repository_root();
    DTCL_CHECK(!repo.empty(), ErrorKind::kUsage, "--base-config",
               "cannot find the repository's configs/ directory; pass --base-config FILE");
    o.base_config = repo + "/configs/dtcl_tiny_synth.yaml";
  } else {
    o.base_config = fs::absolute(o.base_config).lexically_normal().string();
  }

  const auto st = synth::generate_dataset(o);
  if (!p.has("--quiet")) {
    const std::string root = fs::absolute(o.out).lexically_normal().string();
    const bool av2 = o.format == synth::OutputFormat::kAv2;
    std::printf("synth: %d %s x %d %s (%d images %s, %d lidar sweeps) -> %s\n", st.scenes,
                av2 ? "av2 logs" : "scenes", o.frames, av2 ? "sweeps" : "key frames", st.images,
                synth::size_name(o.size), st.sweeps, root.c_str());
    std::printf("synth: %.2f s total; rendering %.1f images/s on %d threads\n", st.seconds,
                st.images_per_second, st.threads);
    std::printf("synth: splits train %d / val %d %s; config %s/config.yaml\n", st.train_scenes,
                st.val_scenes, av2 ? "logs" : "scenes", root.c_str());
    if (st.towns > 1) {
      std::printf("synth: %d towns; geographic splits train %d / val %d scenes (whole towns)\n",
                  st.towns, st.geographic_train_scenes, st.geographic_val_scenes);
    }
    if (!st.preview_path.empty()) std::printf("synth: preview %s\n", st.preview_path.c_str());
  }
  return 0;
}

}  // namespace dtcl::cli
