// The synthetic-world options the tests share: a fresh temporary
// output directory, 2 threads and the tiny base config (so config.yaml is
// written).
#pragma once

#include <cstdint>
#include <map>
#include <string>

#include "synth/synth_dataset.h"
#include "test_paths.h"

namespace dtcl::test {

inline std::string tiny_synth_base_config() {
  return source_dir() + "/configs/dtcl_tiny_synth.yaml";
}

inline synth::SynthOptions synth_test_options(const std::string& tag, int scenes, int frames,
                                              uint64_t seed) {
  synth::SynthOptions o;
  o.out = make_temp_dir(tag);
  o.scenes = scenes;
  o.frames = frames;
  o.seed = seed;
  o.threads = 2;
  o.base_config = tiny_synth_base_config();
  return o;
}

/// The root of a synthetic world generated once per test process and tag
/// (scenes x frames key frames, seed), shared by the tests of a file.
inline const std::string& synth_world(const std::string& tag, int scenes, int frames,
                                      uint64_t seed) {
  static std::map<std::string, std::string> roots;
  auto it = roots.find(tag);
  if (it != roots.end()) return it->second;
  const synth::SynthOptions o = synth_test_options(tag, scenes, frames, seed);
  synth::generate_dataset(o);
  return roots[tag] = o.out;
}

}  // namespace dtcl::test
