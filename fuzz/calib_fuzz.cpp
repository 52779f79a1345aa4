// libFuzzer target for the calibration JSON of `dtcl infer --calib FILE`
// (read_calib_json), and for what is built from it: the per-camera
// projections, the written form (calib_json) read back, and a sample of one
// frame with history.
//
// Input: the file. The expected camera list is the file's own (its
// cameras[].name strings) so that inputs get past the camera-order check;
// inputs without one are read with a single CAM_FRONT.
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/error.h"
#include "data/calib/calib_json.h"
#include "fuzz_input.h"

namespace {

std::vector<std::string> camera_names(const uint8_t* data, size_t size) {
  const nlohmann::json j =
      nlohmann::json::parse(data, data + size, nullptr, /*allow_exceptions=*/false);
  std::vector<std::string> names;
  if (j.is_object() && j.contains("cameras") && j["cameras"].is_array()) {
    for (const auto& c : j["cameras"]) {
      if (c.is_object() && c.contains("name") && c["name"].is_string()) names.push_back(c["name"]);
    }
  }
  if (names.empty()) names.push_back("CAM_FRONT");
  return names;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const dtcl::fuzz::TempDir dir;
  const std::string path = dir.write("calib.json", data, size);
  const std::vector<std::string> names = camera_names(data, size);
  std::vector<std::string> images;
  for (size_t i = 0; i < names.size(); ++i) images.push_back("img" + std::to_string(i) + ".jpg");
  try {
    const dtcl::data::FrameInfo frame = dtcl::data::read_calib_json(path, images, names);
    const dtcl::data::FrameInfo again =
        dtcl::data::frame_from_calib_json(dtcl::data::calib_json(frame), "written", images, names);
    if (again.cameras.size() != frame.cameras.size()) __builtin_trap();
    (void)dtcl::data::single_frame_sample(frame, 2);
  } catch (const dtcl::Error&) {
  }
  return 0;
}
